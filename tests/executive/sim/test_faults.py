"""Every fault kind, against the simulator, asserted on its trace."""

import time

import pytest

from executive.sim.faults import FaultError, parse_fault
from tests.conftest import read_trace
from tests.executive.sim.client import Gcs, M


def _run(g, seconds):
    end = time.monotonic() + seconds
    while time.monotonic() < end:
        g.recv()


def test_parse_errors():
    for bad in ["loss", "loss:2", "outage:3", "battery:x@1", "gps:found@3", "nack:nope", "warp:1",
                "loss:0.5@30", "nack:denied@10", "mode:BOGUS@10", "garbage:2", "garbage:0.1@5",
                "ack:ARM", "ack:NOPE=1", "ack:400=OOPS", "ack:400=256", "ack:400=1@3", "late:1.5", "late:0.2@4",
                "disorder:x"]:
        with pytest.raises(FaultError):
            parse_fault(bad)
    assert parse_fault("outage:8@30").at == 30 and parse_fault("nack:no_space").value == M.MAV_MISSION_NO_SPACE
    assert parse_fault("mode:posctl@5").value == "POSCTL" and parse_fault("garbage:0.1").value == 0.1
    assert parse_fault("ack:COMPONENT_ARM_DISARM=42").value == (M.MAV_CMD_COMPONENT_ARM_DISARM, 42)
    assert parse_fault("ack:176=temporarily_rejected").value == (176, M.MAV_RESULT_TEMPORARILY_REJECTED)
    assert parse_fault("late:0.3").value == 0.3 and parse_fault("disorder:0.2").value == 0.2


@pytest.mark.parametrize("kind, dir_", [("loss", None), ("loss-in", "in"), ("loss-out", "out")])
def test_loss(make_sim, kind, dir_):
    sim = make_sim(faults=[f"{kind}:0.5"], seed=5)
    g = Gcs(sim.transport.address[1], expect_heartbeat=False)  # the link is lossy
    for _ in range(40):
        g.conn.mav.heartbeat_send(M.MAV_TYPE_GCS, M.MAV_AUTOPILOT_INVALID, 0, 0, 0)
        g.conn.mav.request_data_stream_send(1, 1, M.MAV_DATA_STREAM_EXTENDED_STATUS, 10, 1)
        _run(g, 0.1)
    g.close()
    trace = [r for r in read_trace(sim.trace_path) if "dir" in r]
    for d in ("in", "out"):
        recs = [r for r in trace if r["dir"] == d]
        dropped = sum(1 for r in recs if r.get("dropped"))
        if dir_ in (None, d):
            assert 0.25 < dropped / len(recs) < 0.75, (d, dropped, len(recs))
        else:
            assert dropped == 0


def test_outage_silences_both_directions(make_sim, gcs_for):
    sim = make_sim(faults=["outage:1.5@2"], speedup=4)  # from 0.5 s wall, for 1.5 wall seconds
    g = gcs_for(sim)
    for _ in range(30):
        g.conn.mav.heartbeat_send(M.MAV_TYPE_GCS, M.MAV_AUTOPILOT_INVALID, 0, 0, 0)
        _run(g, 0.1)
    trace = read_trace(sim.trace_path)
    start = next(r for r in trace if r.get("event") == "fault" and r["kind"] == "outage")
    during = [r for r in trace if "dir" in r and start["wall"] < r["wall"] < start["wall"] + 1.5]
    after = [r for r in trace if "dir" in r and r["wall"] > start["wall"] + 1.6]
    assert during and all(r.get("dropped") for r in during)
    assert {r["dir"] for r in during} == {"in", "out"}
    assert after and not any(r.get("dropped") for r in after)


def test_battery_drop(make_sim, gcs_for):
    # 20 simulated seconds: 2 s of wall time at 10x, so that the first SYS_STATUS comes before the fault on a loaded
    # machine too (at 2 s, 0.2 s of wall time, one CI run read 29 % in the first)
    sim = make_sim(faults=["battery:30@20"], speedup=10)
    g = gcs_for(sim)
    g.request_streams()
    m = g.wait("SYS_STATUS", 3)
    assert m.battery_remaining >= 99 and m.voltage_battery > 12400
    low = g.wait("SYS_STATUS", 8, lambda m: m.battery_remaining <= 30)
    assert low is not None and low.voltage_battery < 11200
    bat = g.wait("BATTERY_STATUS", 3)
    assert bat.battery_remaining <= 30
    assert any(r.get("event") == "fault" and r["kind"] == "battery" for r in read_trace(sim.trace_path))


def test_reboot(make_sim, gcs_for):
    sim = make_sim(faults=["reboot:1.0@20"], speedup=10, gps_delay_s=5.0)
    g = gcs_for(sim)
    g.request_streams()
    items = [(16, 0, 0, 0, 0, 0), (22, 6, 0, 0, 0, 10), (16, 6, 0, -30.07, -51.12, 10)]
    assert g.upload(items) == M.MAV_MISSION_ACCEPTED
    while g.set_mode("GUIDED") != M.MAV_RESULT_ACCEPTED:
        time.sleep(0.05)
    assert g.command(M.MAV_CMD_COMPONENT_ARM_DISARM, 1) == M.MAV_RESULT_ACCEPTED
    assert g.command(M.MAV_CMD_NAV_TAKEOFF, 0, 0, 0, 0, 0, 0, 10) == M.MAV_RESULT_ACCEPTED
    before = g.wait("GLOBAL_POSITION_INT", 3, lambda m: m.relative_alt > 5000)
    heard = time.monotonic()
    assert before is not None
    # At 20 s of its time it restarts: a second of silence, then a fresh autopilot.
    assert g.wait("HEARTBEAT", 5, lambda m: not m.base_mode & M.MAV_MODE_FLAG_SAFETY_ARMED) is not None
    events = [r for r in read_trace(sim.trace_path) if r.get("event") in ("crashed", "rebooted")]
    assert [e["event"] for e in events] == ["crashed", "rebooted"] and events[1]["armed"]
    assert g.wait("SYS_STATUS", 2) is None  # what was asked for is forgotten
    g.request_streams()
    after = g.wait("GLOBAL_POSITION_INT", 3)
    # Its time since boot (at its speed-up, as SITL's) went back: by the 20 s it had run, less its silence.
    unbroken_ms = before.time_boot_ms + (time.monotonic() - heard) * 1000 * 10
    assert after.time_boot_ms < unbroken_ms - 500, (after.time_boot_ms, unbroken_ms)
    assert after.relative_alt == 0  # it fell where it was
    assert g.wait("BATTERY_STATUS", 3).current_consumed < 10  # its monitor counts from its boot
    assert len(g.download()) == 3  # the mission is in its storage


def test_gps_lost(make_sim, gcs_for):
    sim = make_sim(faults=["gps:lost@2"], speedup=10)
    g = gcs_for(sim)
    g.request_streams()
    assert g.wait("GPS_RAW_INT", 3, lambda m: m.fix_type == 3) is not None
    assert g.wait("GPS_RAW_INT", 3, lambda m: m.fix_type <= 1) is not None
    assert g.set_mode("AUTO") == M.MAV_RESULT_FAILED
    assert g.set_mode("GUIDED") == M.MAV_RESULT_FAILED
    assert g.set_mode("LOITER") == M.MAV_RESULT_FAILED
    ekf = g.wait("EKF_STATUS_REPORT", 3)
    assert not ekf.flags & M.EKF_POS_HORIZ_ABS
    trace = read_trace(sim.trace_path)
    lost = next(r for r in trace if r.get("event") == "fault" and r["kind"] == "gps")
    fixes = [r["fields"]["fix_type"] for r in trace if r.get("type") == "GPS_RAW_INT" and r["wall"] > lost["wall"]]
    assert fixes and set(fixes) == {1}
    refusals = [r["fields"]["result"] for r in trace if r.get("type") == "COMMAND_ACK" and r["wall"] > lost["wall"]]
    assert refusals and set(refusals) == {M.MAV_RESULT_FAILED}


def test_nack(make_sim, gcs_for):
    sim = make_sim(faults=["nack:denied"])
    g = gcs_for(sim)
    items = [(16, 0, 0, 0, 0, 0), (22, 6, 0, 0, 0, 10)]
    assert g.upload(items) == M.MAV_MISSION_DENIED
    assert g.upload(items) == M.MAV_MISSION_ACCEPTED  # only the next upload
    acks = [r["fields"]["type"] for r in read_trace(sim.trace_path) if r.get("type") == "MISSION_ACK"]
    assert acks == [M.MAV_MISSION_DENIED, M.MAV_MISSION_ACCEPTED]


def test_ack(make_sim, gcs_for):
    sim = make_sim(faults=["ack:COMPONENT_ARM_DISARM=42", "ack:COMPONENT_ARM_DISARM=denied"])
    g = gcs_for(sim)
    g.wait_standby()
    answers = [g.command(M.MAV_CMD_COMPONENT_ARM_DISARM, 1) for _ in range(3)]
    assert answers[:2] == [42, M.MAV_RESULT_DENIED]  # as the faults said, in order, then the vehicle's own
    assert [e["result"] for e in read_trace(sim.trace_path) if e.get("event") == "odd_ack"] == [42, 2]


def test_dup(make_sim, gcs_for):
    sim = make_sim(faults=["dup:1.0"])
    g = gcs_for(sim)
    items = [(16, 0, 0, 0, 0, 0)] + [(16, 6, 0, -30.07, -51.12, 10)] * 5
    assert g.upload(items) == M.MAV_MISSION_ACCEPTED
    seqs = [r["fields"]["seq"] for r in read_trace(sim.trace_path)
            if r.get("type") == "MISSION_REQUEST" and r["dir"] == "out"]
    assert seqs == [0, 0, 1, 1, 2, 2, 3, 3, 4, 4, 5, 5]


def test_disorder(make_sim, gcs_for):
    sim = make_sim(faults=["disorder:1.0"], seed=3)
    g = gcs_for(sim)
    items = [(16, 0, 0, 0, 0, 0)] + [(16, 6, 0, -30.07, -51.12 + n / 1000, 10) for n in range(1, 6)]
    assert g.upload(items) == M.MAV_MISSION_ACCEPTED
    seqs = [r["fields"]["seq"] for r in read_trace(sim.trace_path)
            if r.get("type") == "MISSION_REQUEST" and r["dir"] == "out"]
    # Before each item after the first, one already received is asked for again: out of order, then on.
    assert seqs[0] == 0 and len(seqs) == 11, seqs
    for n in range(1, 6):
        again, nxt = seqs[2 * n - 1], seqs[2 * n]
        assert again < n and nxt == n, seqs
    # The answers to those were taken without an INVALID_SEQUENCE, and what was kept is what was sent.
    acks = [r["fields"]["type"] for r in read_trace(sim.trace_path) if r.get("type") == "MISSION_ACK"]
    assert acks == [M.MAV_MISSION_ACCEPTED]
    kept = g.download()
    assert [round(m.y / 1e7, 5) for m in kept[1:]] == [round(-51.12 + n / 1000, 5) for n in range(1, 6)]


def test_late(make_sim, gcs_for):
    sim = make_sim(faults=["late:1.0"], seed=4)
    g = gcs_for(sim)
    g.wait_standby()
    sent = time.monotonic()
    g.conn.mav.command_long_send(1, 1, M.MAV_CMD_REQUEST_MESSAGE, 0, M.MAVLINK_MSG_ID_AUTOPILOT_VERSION,
                                 0, 0, 0, 0, 0, 0)
    ack = g.wait("COMMAND_ACK", 5, lambda m: m.command == M.MAV_CMD_REQUEST_MESSAGE)
    waited = time.monotonic() - sent
    late = [e for e in read_trace(sim.trace_path) if e.get("event") == "late_ack"]
    assert ack is not None and ack.result == M.MAV_RESULT_ACCEPTED and len(late) == 1, late
    # Only the ack was held, for its drawn time.
    assert 0.3 <= late[0]["delay_s"] <= 3.0 and waited >= late[0]["delay_s"] - 0.05, (waited, late)


def test_a_fault_timed_from_arming_falls_that_long_after_the_first_arming(make_sim, gcs_for):
    # A drop-out in flight however long the executive took to get there (a loaded CI machine: 130 s of a 10x
    # simulator's clock before take-off, and a battery fault at @100 fell on the ground).
    assert parse_fault("battery:30@armed+5").after_arming and parse_fault("battery:30@armed+5").at == 5
    assert not parse_fault("battery:30@5").after_arming
    for bad in ("battery:30@armed+", "battery:30@armed+x", "battery:30@-1", "loss:0.1@armed+3"):
        with pytest.raises(FaultError):
            parse_fault(bad)
    sim = make_sim(faults=["battery:30@armed+5"], speedup=10)
    g = gcs_for(sim)
    g.request_streams()
    _run(g, 1.5)  # 15 simulated seconds on the ground: past @5, and nothing falls
    assert not any(r.get("event") == "fault" for r in read_trace(sim.trace_path))
    while g.set_mode("GUIDED") != M.MAV_RESULT_ACCEPTED:
        time.sleep(0.05)
    assert g.command(M.MAV_CMD_COMPONENT_ARM_DISARM, 1) == M.MAV_RESULT_ACCEPTED
    assert g.wait("SYS_STATUS", 5, lambda m: m.battery_remaining <= 30) is not None
    trace = read_trace(sim.trace_path)
    armed = next(r["sim"] for r in trace if r.get("event") == "armed")
    fault = next(r["sim"] for r in trace if r.get("event") == "fault" and r["kind"] == "battery")
    assert fault - armed == pytest.approx(5.0, abs=0.5)


def test_mode_change_by_the_pilot(make_sim, gcs_for):
    sim = make_sim(faults=["mode:LOITER@1"], speedup=10)
    g = gcs_for(sim)
    assert g.wait("HEARTBEAT", 3, lambda m: m.custom_mode == 5) is not None
    events = [r for r in read_trace(sim.trace_path) if r.get("event") == "mode"]
    assert events[-1]["mode"] == "LOITER"


def test_push_towards_a_bearing():
    """push:M/BEARING@T moves the vehicle M metres towards BEARING; push:M@T still moves it east."""
    import math

    from executive.mission.geodesy import distance_m
    from executive.sim.geometry import ne_to
    from executive.sim.vehicle_model import Config, VehicleModel
    assert parse_fault("push:40/200@12").value == (40.0, 200.0) and parse_fault("push:40/200@12").at == 12
    assert parse_fault("push:300@5").value == (300.0, 90.0)
    for bad in ("push:x@3", "push:40/north@3", "push:40/@3"):
        with pytest.raises(FaultError):
            parse_fault(bad)
    for spec, expected in (("push:40/200@1", 200.0), ("push:300@1", 90.0)):
        model = VehicleModel(Config())
        lat, lon = model.lat, model.lon
        model.push(*parse_fault(spec).value)
        assert distance_m(lat, lon, model.lat, model.lon) == pytest.approx(parse_fault(spec).value[0], rel=3e-3)
        north, east = ne_to(lat, lon, model.lat, model.lon)
        assert math.degrees(math.atan2(east, north)) % 360 == pytest.approx(expected, abs=0.1)
