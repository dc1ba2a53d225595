"""The telemetry store: link state and outages as the tree sees them, on a clock the test keeps."""

import dataclasses

import pytest
from pymavlink.dialects.v20 import ardupilotmega as mavlink2

from executive.mavlink.heard import HeardTelemetry
from executive.mavlink.link_state import LinkChange
from executive.mavlink.snapshot import Snapshot
from executive.mavlink.telemetry import SAFETY_FIELDS, TelemetryStore

M = mavlink2
ENCODER = M.MAVLink(None, srcSystem=1, srcComponent=1)


def _heartbeat():
    msg = ENCODER.heartbeat_encode(M.MAV_TYPE_QUADROTOR, M.MAV_AUTOPILOT_ARDUPILOTMEGA,
                                   M.MAV_MODE_FLAG_CUSTOM_MODE_ENABLED, 0, M.MAV_STATE_STANDBY)
    msg.pack(ENCODER)
    return msg


class Clock:
    t = 100.0

    def __call__(self):
        return self.t


def test_an_outage_the_tree_saw_is_counted_without_the_readers_check():
    clock = Clock()
    store = TelemetryStore(link_timeout_s=3.0, clock=clock)
    assert not store.snapshot().link_ok  # no heartbeat yet: not up, and not an outage either
    store.update(_heartbeat())
    assert store.snapshot().link_ok
    clock.t += 3.5
    lost = store.snapshot()
    assert not lost.link_ok and lost.link_outages == 1
    assert store.snapshot().link_outages == 1  # counted once
    store.update(_heartbeat())
    assert store.snapshot().link_ok and store.snapshot().link_outages == 1
    clock.t += 3.5
    # The link's one state: its changes, whoever noticed them (two snapshots, then the reader's check), in order.
    assert store.check_link() == [LinkChange.FOUND, LinkChange.LOST, LinkChange.BACK, LinkChange.LOST]
    assert not store.link_up and store.snapshot().link_outages == 2 and store.check_link() == []


def test_the_link_going_and_coming_back_wakes_the_runner_once_each():
    clock = Clock()
    store = TelemetryStore(link_timeout_s=3.0, clock=clock)
    woken = []
    store.on_safety_change = lambda: woken.append(store.link_up)
    store.update(_heartbeat())
    store.update(_heartbeat())
    clock.t += 3.5
    store.check_link()
    store.check_link()
    store.update(_heartbeat())
    assert woken == [True, False, True]


def test_the_stores_record_is_the_snapshots_fields_and_the_safety_fields_are_among_them():
    snapshot_fields = {f.name: f for f in dataclasses.fields(Snapshot)}
    for f in dataclasses.fields(HeardTelemetry):
        assert f.name in snapshot_fields, f.name
        assert (f.type, f.default) == (snapshot_fields[f.name].type, snapshot_fields[f.name].default), f.name
    heard = {f.name for f in dataclasses.fields(HeardTelemetry)}
    assert set(SAFETY_FIELDS) <= heard  # a name that is no field would never change: a dead entry
    # What a snapshot adds to the record: the clocks, the link's state and what the store keeps as sequences.
    assert set(snapshot_fields) - heard == {"time", "heartbeat_age_s", "link_ok", "link_outages", "mission_reached",
                                             "statustext", "own_upload_open"}


def test_a_short_gap_is_not_an_outage():
    clock = Clock()
    store = TelemetryStore(link_timeout_s=3.0, clock=clock)
    store.update(_heartbeat())
    clock.t += 2.9
    assert store.snapshot().link_ok and store.snapshot().link_outages == 0


def _statustext(text, text_id=0, chunk=0):
    msg = ENCODER.statustext_encode(M.MAV_SEVERITY_CRITICAL, text.encode(), text_id, chunk)
    msg.pack(ENCODER)
    return msg


def test_a_statustext_split_into_chunks_is_one_line():
    # As PX4 sends its arming refusal: 50 characters, then the rest, under one id.
    store = TelemetryStore()
    whole = "Arming denied: Resolve system health failures first"
    store.update(_statustext(whole[:50], text_id=7, chunk=0))
    assert store.snapshot().statustext == ()
    store.update(_statustext(whole[50:], text_id=7, chunk=1))
    store.update(_statustext("PreArm: Need Alt Estimate"))
    snap = store.snapshot()
    assert snap.statustext == (whole, "PreArm: Need Alt Estimate")
    assert snap.last_prearm() == "PreArm: Need Alt Estimate"


def test_px4s_refusal_is_an_arming_reason():
    store = TelemetryStore()
    store.update(_statustext("Arming denied: Resolve system health failures firs", text_id=3, chunk=0))
    store.update(_statustext("t", text_id=3, chunk=1))
    assert store.snapshot().last_prearm() == "Arming denied: Resolve system health failures first"


def test_mission_state_from_mission_current():
    store = TelemetryStore()
    msg = ENCODER.mission_current_encode(7, 8, 5, 1)  # seq 7 of 8, MISSION_STATE_COMPLETE, in mission mode
    msg.pack(ENCODER)
    store.update(msg)
    assert (store.snapshot().mission_current_seq, store.snapshot().mission_state) == (7, 5)


def test_a_position_of_0_0_is_no_position():
    # ArduPilot streams GLOBAL_POSITION_INT with lat/lon 0 before its EKF has an origin.
    store = TelemetryStore(clock=Clock())
    for lat, lon in ((0, 0), (-300720000, -511200000), (0, 0)):
        msg = ENCODER.global_position_int_encode(1000, lat, lon, 70000, 0, 0, 0, 0, 0)
        msg.pack(ENCODER)
        store.update(msg)
        if lat == -300720000:
            assert store.snapshot().has_position
    t = store.snapshot()
    assert t.lat_deg == -30.072 and t.lon_deg == -51.12  # the 0/0 after it is not taken either


def test_mission_current_of_uint16_max_is_no_item():
    """PX4 1.17 SITL sent seq 65535 right after MISSION_START: not an item (it put every PoI behind the vehicle)."""
    store = TelemetryStore()
    store.update(ENCODER.mission_current_encode(2, 8, 3, 1))
    store.update(ENCODER.mission_current_encode(65535, 8, 3, 1))
    assert store.snapshot().mission_current_seq == 2


def _position(boot_ms, lat=-30.07, lon=-51.12):
    msg = ENCODER.global_position_int_encode(boot_ms, round(lat * 1e7), round(lon * 1e7), 80000, 30000, 0, 0, 0, 0)
    msg.pack(ENCODER)
    return msg


def test_time_since_boot_going_back_is_a_reboot_and_what_the_autopilot_forgot_is_forgotten():
    store = TelemetryStore()
    home = ENCODER.home_position_encode(round(-30.07 * 1e7), round(-51.12 * 1e7), 70000, 0, 0, 0, [1, 0, 0, 0],
                                        0, 0, 0)
    home.pack(ENCODER)
    for msg in (_heartbeat(), home, _position(120_000), _position(120_100), _position(119_000)):
        store.update(msg)
    assert store.snapshot().autopilot_reboots == 0 and not store.take_reboot()  # 1 s back: jitter, no reboot
    store.update(_position(3_400, lat=-30.071))  # back to 3.4 s: a fresh autopilot
    after = store.snapshot()
    assert after.autopilot_reboots == 1 and store.take_reboot() and not store.take_reboot()
    assert after.home_lat_deg is None and after.landed_state is None  # to be heard again from it
    assert after.lat_deg == -30.071  # its position is as good as ever
    store.update(_position(0xFFFFFFFF - 1000))
    store.update(_position(500))  # uint32 milliseconds wrapping after 49.7 days: no reboot
    assert store.snapshot().autopilot_reboots == 1


def test_a_snapshot_of_the_stores_values_is_the_one_the_dataclass_would_build():
    store = TelemetryStore(clock=Clock())
    store.update(_heartbeat())
    position = ENCODER.global_position_int_encode(1000, 385324809, -1560429070, 1092500, 40000, 0, 0, 0, 0)
    position.pack(ENCODER)
    store.update(position)
    snap = store.snapshot()
    assert snap == Snapshot(**{f.name: getattr(snap, f.name) for f in dataclasses.fields(Snapshot)})
    assert (snap.armed, snap.lat_deg, snap.alt_rel_m, snap.heartbeats, snap.bad_frames) == (False, 38.5324809, 40.0, 1,
                                                                                             0)
    assert Snapshot.of({}) == Snapshot()
    assert dataclasses.replace(snap, armed=True).armed and not snap.armed  # still frozen, still a dataclass
    with pytest.raises(dataclasses.FrozenInstanceError):
        snap.armed = True  # type: ignore[misc]
    with pytest.raises(TypeError, match="battery_pct"):
        Snapshot.of({"battery_pct": 50.0})


def _text(text):
    return ENCODER.statustext_encode(M.MAV_SEVERITY_INFO, text.encode())


def test_flight_plan_received_after_our_own_upload_is_ours_and_any_other_is_another_stations():
    # ArduCopter 4.1 SITL says it right before the MISSION_ACK of our upload (measured).
    clock = Clock()
    store = TelemetryStore(clock=clock)
    store.note_own_mission_write(upload=13)
    store.update(_text("Flight plan received"))
    store.update(ENCODER.mission_ack_encode(1, 191, M.MAV_MISSION_ACCEPTED, M.MAV_MISSION_TYPE_MISSION))
    assert store.snapshot().foreign_plans == 0
    clock.t += 1
    store.update(_text("Flight plan received"))  # once per upload: this one is not ours
    assert store.snapshot().foreign_plans == 1
    store.note_own_mission_write(upload=13)  # our next upload; its text comes just after its ACK
    store.update(ENCODER.mission_ack_encode(1, 191, M.MAV_MISSION_ACCEPTED, M.MAV_MISSION_TYPE_MISSION))
    clock.t += 0.5
    store.update(_text("Flight plan received"))
    assert store.snapshot().foreign_plans == 1
    clock.t += 60
    store.update(_text("Flight plan received"))
    assert store.snapshot().foreign_plans == 2


def test_a_fence_upload_is_no_mission_write_and_its_ack_closes_nothing():
    store = TelemetryStore(clock=Clock())
    store.update(ENCODER.mission_ack_encode(1, 191, M.MAV_MISSION_ACCEPTED, M.MAV_MISSION_TYPE_FENCE))
    store.update(_text("Flight plan received"))
    s = store.snapshot()
    assert s.foreign_plans == 1 and s.own_mission_writes == 0 and s.own_mission_write_time is None


def test_own_writes_are_counted_with_the_time_of_the_last_and_of_our_uploads_ack():
    clock = Clock()
    store = TelemetryStore(clock=clock)
    store.note_own_mission_write(upload=13)
    clock.t += 4
    store.update(ENCODER.mission_ack_encode(1, 191, M.MAV_MISSION_ACCEPTED, M.MAV_MISSION_TYPE_MISSION))
    s = store.snapshot()
    assert s.own_mission_writes == 1 and s.own_mission_write_time == 104 and s.own_mission_count == 13
    clock.t += 1
    store.note_own_mission_write()
    s = store.snapshot()
    assert s.own_mission_writes == 2 and s.own_mission_write_time == 105


def test_mission_total_from_mission_current_where_the_autopilot_sends_it():
    store = TelemetryStore(clock=Clock())
    store.update(ENCODER.mission_current_encode(3))  # ArduCopter 4.1 leaves the extension off: reads 0
    assert store.snapshot().mission_total is None
    store.update(ENCODER.mission_current_encode(3, 13, M.MISSION_STATE_ACTIVE))
    assert store.snapshot().mission_total == 13
    store.update(ENCODER.mission_current_encode(0, 65535, 1))  # PX4 with no mission
    assert store.snapshot().mission_total == 0


def test_our_upload_is_open_until_its_mission_ack_or_its_time_runs_out():
    clock = Clock()
    store = TelemetryStore(clock=clock)
    store.note_own_mission_write(upload=13)
    assert store.snapshot().own_upload_open
    store.update(ENCODER.mission_ack_encode(1, 191, M.MAV_MISSION_ACCEPTED, M.MAV_MISSION_TYPE_MISSION))
    assert not store.snapshot().own_upload_open
    store.note_own_mission_write(upload=13)  # never acked (the link went)
    clock.t += 61
    assert not store.snapshot().own_upload_open


def test_a_refused_upload_of_ours_is_said_until_one_is_accepted():
    clock = Clock()
    store = TelemetryStore(clock=clock)
    store.note_own_mission_write(upload=13)
    store.update(ENCODER.mission_ack_encode(1, 191, M.MAV_MISSION_INVALID_SEQUENCE, M.MAV_MISSION_TYPE_MISSION))
    s = store.snapshot()
    assert s.own_upload_refused and not s.own_upload_open
    # ArduPilot keeps the upload open after INVALID_SEQUENCE: its ACCEPTED then ends it well.
    store.update(ENCODER.mission_ack_encode(1, 191, M.MAV_MISSION_ACCEPTED, M.MAV_MISSION_TYPE_MISSION))
    assert not store.snapshot().own_upload_refused
    store.note_own_mission_write(upload=13)
    clock.t += 61  # never acked
    s = store.snapshot()
    assert s.own_upload_refused and not s.own_upload_open
