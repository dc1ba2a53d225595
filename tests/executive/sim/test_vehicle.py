"""The simulator's ArduCopter behaviour, over real MAVLink from a plain pymavlink ground station."""

import time

import pytest

from executive.sim.vehicle_model import Config, VehicleModel
from tests.conftest import read_trace
from tests.executive.sim.client import M

HOME = (-30.0720, -51.1200)


def _items(n):
    items = [(M.MAV_CMD_NAV_WAYPOINT, 0, 0, 0, 0, 0),  # home placeholder
             (M.MAV_CMD_NAV_TAKEOFF, 6, 0, 0, 0, 20)]
    for i in range(n - 3):
        items.append((M.MAV_CMD_NAV_WAYPOINT, 6, 0, HOME[0] - 0.0001 * (1 + i % 3), HOME[1] + 0.0001 * (i % 2), 20))
    items.append((M.MAV_CMD_NAV_RETURN_TO_LAUNCH, 2, 0, 0, 0, 0))
    return items[:n] if n < 3 else items


def test_mission_messages_are_ignored_while_it_calibrates_at_boot(make_sim, gcs_for):
    sim = make_sim(speedup=1, gps_delay_s=1000, boot_s=3.0)
    g = gcs_for(sim)
    g.conn.mav.mission_count_send(1, 1, 3, 0)
    assert g.wait("MISSION_REQUEST", 1.0) is None
    assert g.wait_standby() is not None
    assert g.upload(_items(3)) == M.MAV_MISSION_ACCEPTED


def test_home_reads_0_0_until_the_vehicle_has_one(make_sim, gcs_for):
    sim = make_sim(speedup=10, gps_delay_s=10000)
    g = gcs_for(sim)
    assert g.wait_standby() is not None
    assert g.upload(_items(3)) == M.MAV_MISSION_ACCEPTED
    home = g.download()[0]
    assert (home.command, home.frame, home.x, home.y) == (M.MAV_CMD_NAV_WAYPOINT, 0, 0, 0)


def test_kept_as_ardupilot_keeps_it_and_unsupported_refused(make_sim, gcs_for):
    sim = make_sim(speedup=10, gps_delay_s=10000)
    g = gcs_for(sim)
    assert g.wait_standby() is not None
    items = _items(3)
    items.insert(2, (M.MAV_CMD_NAV_WAYPOINT, 6, 2.5, HOME[0], HOME[1], 30.129))
    assert g.upload(items) == M.MAV_MISSION_ACCEPTED
    wp = g.download()[2]
    assert (wp.frame, wp.param1, round(wp.z, 4)) == (3, 2.0, 30.12)
    photo = items[:2] + [(M.MAV_CMD_IMAGE_START_CAPTURE, 2, 0, 0, 0, 0)] + items[2:]
    assert g.upload(photo) == M.MAV_MISSION_UNSUPPORTED


@pytest.mark.parametrize("n", [3, 500])
def test_pymavlink_gcs_uploads_reads_back_arms_flies_and_lands(make_sim, gcs_for, n):
    sim = make_sim(speedup=50 if n < 100 else 100, prearm_s=5, gps_delay_s=20)
    g = gcs_for(sim)
    g.request_streams()
    items = _items(n)
    assert g.upload(items) == M.MAV_MISSION_ACCEPTED
    end = time.monotonic() + 10
    while sim.model.home is None and time.monotonic() < end:  # home comes with the position estimate
        time.sleep(0.05)
    got = g.download()
    assert len(got) == n
    assert (got[0].x, got[0].y) == (round(HOME[0] * 1e7), round(HOME[1] * 1e7))  # seq 0 is home
    for seq in range(1, n):
        cmd, frame, _p1, lat, lon, alt = items[seq]
        kept_frame = {6: 3, 2: 0}[frame]  # as ArduCopter reports them back
        assert (got[seq].command, got[seq].frame, got[seq].x, got[seq].y, got[seq].z) == \
            (cmd, kept_frame, int(lat * 1e7), int(lon * 1e7), alt)
    # Armed only once ready: GUIDED needs the position estimate.
    while g.set_mode("GUIDED") != M.MAV_RESULT_ACCEPTED:
        time.sleep(0.05)
    assert g.command(M.MAV_CMD_COMPONENT_ARM_DISARM, 1) == M.MAV_RESULT_ACCEPTED
    assert g.set_mode("AUTO") == M.MAV_RESULT_ACCEPTED
    assert g.command(M.MAV_CMD_MISSION_START) == M.MAV_RESULT_ACCEPTED
    reached = set()
    end = time.monotonic() + (30 if n == 3 else 60)
    while time.monotonic() < end:
        m = g.recv()
        if m is not None and m.get_type() == "MISSION_ITEM_REACHED":
            if m.seq == 1:
                # As ArduCopter (GCS_MAVLINK_Copter, MISSION_START: start_or_resume only if the mission is not
                # running): a MISSION_START resent while it runs, its first ack late, leaves it where it is.
                assert g.command(M.MAV_CMD_MISSION_START) == M.MAV_RESULT_ACCEPTED
                assert sim.model.mission_seq >= 2
            reached.add(m.seq)
        if m is not None and m.get_type() == "HEARTBEAT" and not m.base_mode & M.MAV_MODE_FLAG_SAFETY_ARMED \
                and reached:
            break
    # The resent MISSION_START's wait for its COMMAND_ACK reads the link too: what it read is in g.seen.
    reached |= {m.seq for m in g.seen if m.get_type() == "MISSION_ITEM_REACHED"}
    assert reached == set(range(1, n))
    events = [r for r in read_trace(sim.trace_path) if "event" in r]
    landed = [e for e in events if e["event"] == "landed"]
    assert landed and abs(landed[-1]["lat"] - HOME[0]) < 1e-5 and abs(landed[-1]["lon"] - HOME[1]) < 1e-5
    after = events[events.index(landed[-1]):]
    assert any(e["event"] == "disarmed" and e["reason"] == "landed" for e in after)
    texts = [m.text for m in g.seen if m.get_type() == "STATUSTEXT"]
    assert "Mission: 1 Takeoff" in texts and "Disarming motors" in texts


def test_arming_rules_of_a_real_arducopter(make_sim, gcs_for):
    sim = make_sim(speedup=10, prearm_s=30, gps_delay_s=60)
    g = gcs_for(sim)
    assert g.command(M.MAV_CMD_COMPONENT_ARM_DISARM, 1) == M.MAV_RESULT_FAILED
    assert any(m.get_type() == "STATUSTEXT" and m.text == "PreArm: Need Alt Estimate" for m in g.seen)
    assert g.set_mode("GUIDED") == M.MAV_RESULT_FAILED  # no position estimate yet
    while g.command(M.MAV_CMD_COMPONENT_ARM_DISARM, 1) != M.MAV_RESULT_ACCEPTED:  # STABILIZE arms early
        time.sleep(0.1)
    assert sim.model.mode == "STABILIZE" and sim.model.armed
    assert g.wait("STATUSTEXT", 5, lambda m: m.text == "Disarming motors") is not None  # idle: DISARM_DELAY
    assert not sim.model.armed
    assert sim.model.t < 60  # all of that before the position estimate


def test_set_mode_message_is_acked_as_command_11(make_sim, gcs_for):
    sim = make_sim()
    g = gcs_for(sim)
    g.conn.mav.set_mode_send(1, M.MAV_MODE_FLAG_CUSTOM_MODE_ENABLED, 5)
    ack = g.wait("COMMAND_ACK", 3, lambda m: m.command == 11)
    assert ack is not None and ack.result == M.MAV_RESULT_ACCEPTED
    assert sim.model.mode == "LOITER"


def test_unsupported_commands(make_sim, gcs_for):
    g = gcs_for(make_sim())
    assert g.command(M.MAV_CMD_DO_SET_RELAY, 0, 1) == M.MAV_RESULT_UNSUPPORTED


def test_a_servo_no_motor_uses_moves_and_a_gripper_not_enabled_fails_as_on_arducopter(make_sim, gcs_for):
    g = gcs_for(make_sim(params={"GRIP_ENABLE": 0}))
    assert g.command(M.MAV_CMD_DO_SET_SERVO, 9, 1500) == M.MAV_RESULT_ACCEPTED
    assert g.command(M.MAV_CMD_DO_SET_SERVO, 2, 1500) == M.MAV_RESULT_FAILED  # a quad's motor
    assert g.command(M.MAV_CMD_DO_GRIPPER, 1, 0) == M.MAV_RESULT_FAILED


def test_streams_flow_only_when_asked(make_sim, gcs_for):
    g = gcs_for(make_sim())
    t0 = time.monotonic()
    while time.monotonic() - t0 < 1.2:
        g.recv()
    assert {m.get_type() for m in g.seen} == {"HEARTBEAT"}
    assert g.command(M.MAV_CMD_SET_MESSAGE_INTERVAL, M.MAVLINK_MSG_ID_GLOBAL_POSITION_INT, 50000) == 0
    g.seen.clear()
    t0 = time.monotonic()
    while time.monotonic() - t0 < 1.0:
        g.recv()
    n = sum(1 for m in g.seen if m.get_type() == "GLOBAL_POSITION_INT")
    assert 12 <= n <= 25  # 20 Hz asked


def test_guided_takeoff_and_land(make_sim, gcs_for):
    sim = make_sim(speedup=20)
    g = gcs_for(sim)
    assert g.set_mode("GUIDED") == 0
    assert g.command(M.MAV_CMD_COMPONENT_ARM_DISARM, 1) == 0
    assert g.command(M.MAV_CMD_NAV_TAKEOFF, 0, 0, 0, 0, 0, 0, 10) == 0
    end = time.monotonic() + 10
    while sim.model.alt < 9.9 and time.monotonic() < end:
        time.sleep(0.05)
    assert sim.model.alt == pytest.approx(10, abs=0.1)
    assert g.command(M.MAV_CMD_NAV_LAND) == 0
    end = time.monotonic() + 15
    while sim.model.armed and time.monotonic() < end:
        time.sleep(0.05)
    assert not sim.model.armed and sim.model.alt == 0


def test_full_pack_gives_an_iris_flight_time():
    m = VehicleModel(Config(gps_delay_s=0, prearm_s=0, boot_s=0))
    m.step(1)
    m.set_mode("GUIDED")
    m.arm()
    m.takeoff(30)
    minutes = 0
    while m.remaining_pct > 0 and minutes < 40:
        m.step(60)
        minutes += 1
        assert m.armed
    assert 16 <= minutes <= 22
    assert m.voltage < 10.6  # 3S empty
    fresh = VehicleModel()
    assert fresh.voltage == pytest.approx(12.6, abs=0.05)


def test_its_time_since_boot_runs_at_its_speedup_as_sitls_does(make_sim, gcs_for):
    # The executive measures the pack's rate on the autopilot's clock (ChangeMission): at speed-up 5 the
    # simulator drained the pack five times faster than its time_boot_ms said, and an 869 m route was refused.
    sim = make_sim(speedup=10)
    g = gcs_for(sim)
    g.request_streams()
    heard = []  # (when received, time_boot_ms), read as they come
    end = time.monotonic() + 2.0
    while time.monotonic() < end:
        m = g.wait("GLOBAL_POSITION_INT", 0.5)
        if m is not None:
            heard.append((time.monotonic(), m.time_boot_ms))
    (t0, first), (t1, last) = heard[len(heard) // 4], heard[-1]  # past what queued while streams were asked for
    assert last - first > 3 * (t1 - t0) * 1000  # about 10x; 1x before


def test_global_position_int_carries_the_velocity_and_the_heading_it_flies():
    # ArduPilot fills vx, vy (cm/s north, east) and hdg (cdeg); the simulator sent 0 for all three.
    from types import SimpleNamespace

    from executive.sim.streams import _global_position_int
    m = VehicleModel(Config(gps_delay_s=0, prearm_s=0, boot_s=0))
    m.step(1)
    m.set_mode("GUIDED")
    m.arm()
    m.takeoff(30)
    m.step(30)
    m.push(150.0, 90.0)  # 150 m east of home: its RTL flies west
    m.set_mode("RTL")
    m.step(15)
    msg = _global_position_int(SimpleNamespace(boot_ms=lambda: 0), m, M.MAVLink(None))
    assert msg.vy < -300 and abs(msg.vx) < 50, (msg.vx, msg.vy)  # west at its cruise speed
    assert msg.hdg == pytest.approx(27000, abs=100)
    assert msg.vz == pytest.approx(-m.vz * 100, abs=1)
