"""The simulator held to the real ArduCopter: the same scripted exchanges, answers compared field by field.

A plain pymavlink client (not the executive's protocol code) talks to both.
Every difference that remains is listed in KNOWN_DIFFERENCES with its reason;
a new one fails the test.
"""

from __future__ import annotations

import time

import pytest

from executive.autopilots.ardupilot import STORAGE as ARDUPILOT
from executive.autopilots.storage import compare_readback
from executive.mavlink.mavutil_v2 import mavutil
from executive.mavlink.mission_items import MissionItem
from tests.conftest import sim_url
from tests.executive.autopilots.test_mission_storage import ARDUCOPTER_MEASURED, LAT, LON
from tests.sitl.conftest import GroundStation

M = mavutil.mavlink
pytestmark = [pytest.mark.sitl, pytest.mark.timeout(240)]

HOME_ITEM = (16, 0, (0, 0, 0, 0), 0, 0, 0.0)
CORPUS = [HOME_ITEM] + [sent for sent, _ in ARDUCOPTER_MEASURED] + [(177, 2, (3, 2, 0, 0), 0, 0, 0.0)]
UNSUPPORTED = (M.MAV_CMD_IMAGE_START_CAPTURE, M.MAV_CMD_DO_SET_ROI_LOCATION, M.MAV_CMD_DO_SET_ROI_NONE,
               M.MAV_CMD_DO_AUX_FUNCTION, 31000)

# Differences that remain, each with its reason (none today). A new one fails the test.
KNOWN_DIFFERENCES: dict[str, str] = {
    "param BATT_CAPACITY": "each is its own pack: SITL's copter.parm says 3300 mAh, the simulator's is 5100 mAh",
}

# Deliberately not compared, and why.
NOT_COMPARED = {
    "timing": "MISSION_CURRENT and MISSION_ITEM_REACHED are compared as sequences, not times: the simulator's "
              "kinematics are simpler than ArduCopter's.",
    "STATUSTEXT": "texts differ in wording; arming refusals are compared by their COMMAND_ACK result.",
    "arming before readiness": "SITL at speed-up 10 is ready by the first exchange (measured: GUIDED accepted "
                               "0.0 s after connecting), so its refusal window cannot be reached; "
                               "tests/executive/sim and tests/test_survey_e2e.py cover the simulator's refusals.",
}


class Client(GroundStation):
    """The scripted ground station of the differential test (plain pymavlink)."""

    def __init__(self, url: str):
        super().__init__(url)
        self.ts, self.tc = self.target

    def wait_standby(self):
        assert self.recv("HEARTBEAT", 30, lambda m: m.system_status == M.MAV_STATE_STANDBY) is not None

    def upload(self, items, mission_type: int = 0) -> int | None:
        self.conn.mav.mission_count_send(self.ts, self.tc, len(items), mission_type)
        while True:
            m = self.recv(["MISSION_REQUEST", "MISSION_REQUEST_INT", "MISSION_ACK"], 3,
                          lambda m: getattr(m, "mission_type", 0) == mission_type)
            if m is None:
                return None
            if m.get_type() == "MISSION_ACK":
                if m.type == M.MAV_MISSION_INVALID_SEQUENCE:
                    continue
                return m.type
            cmd, frame, p, x, y, z = items[m.seq]
            self.conn.mav.mission_item_int_send(self.ts, self.tc, m.seq, frame, cmd, 0, 1, *p, x, y, z,
                                                mission_type)

    def download(self, mission_type: int = 0):
        self.conn.mav.mission_request_list_send(self.ts, self.tc, mission_type)
        count = self.recv("MISSION_COUNT", 3, lambda m: getattr(m, "mission_type", 0) == mission_type)
        out = []
        for seq in range(count.count):
            self.conn.mav.mission_request_int_send(self.ts, self.tc, seq, mission_type)
            out.append(self.recv("MISSION_ITEM_INT", 3, lambda m, s=seq: m.seq == s))
        self.conn.mav.mission_ack_send(self.ts, self.tc, 0, mission_type)
        return out

    def command(self, cmd, *p):
        p = list(p) + [0] * (7 - len(p))
        self.conn.mav.command_long_send(self.ts, self.tc, cmd, 0, *p)
        ack = self.recv("COMMAND_ACK", 3, lambda m: m.command == cmd)
        return None if ack is None else ack.result

    def set_mode_message(self, name):
        number = mavutil.mode_mapping_byname(M.MAV_TYPE_QUADROTOR)[name]
        self.conn.mav.set_mode_send(self.ts, M.MAV_MODE_FLAG_CUSTOM_MODE_ENABLED, number)
        ack = self.recv("COMMAND_ACK", 3, lambda m: m.command in (M.MAV_CMD_DO_SET_MODE, 11))
        return None if ack is None else (ack.command, ack.result)

# The fence and rally corpus (tests/executive/autopilots/test_mission_storage.py's, measured on both SITLs): two
# polygons, two circles with fractional radii, two rally points in frames 3 and 6 with fractional altitudes; then what
# each refuses: a polygon of 2 vertices, one of 3 that declares 4.
FENCE, RALLY = M.MAV_MISSION_TYPE_FENCE, M.MAV_MISSION_TYPE_RALLY
_D = 10000
_SQUARE = ((-_D, -_D), (_D, -_D), (_D, _D), (-_D, _D))
FENCE_CORPUS = [(5001, 5, (4, 0, 0, 0), LAT + a, LON + b, 0.0) for a, b in _SQUARE] \
    + [(5002, 5, (3, 0, 0, 0), LAT + a, LON + b, 0.0) for a, b in ((3000, 3000), (5000, 3000), (4000, 6000))] \
    + [(5003, 5, (150.37, 0, 0, 0), LAT, LON, 0.0), (5004, 5, (20.55, 0, 0, 0), LAT - 5000, LON - 5000, 0.0)]
RALLY_CORPUS = [(5100, 3, (0, 0, 0, 0), LAT + 4000, LON - 4000, 25.37), (5100, 6, (0, 0, 0, 0), LAT - 4000, LON + 4000,
                                                                         31.005)]
TWO_VERTICES = [(5001, 5, (2, 0, 0, 0), LAT + a, LON, 0.0) for a in (-_D, _D)]
THREE_OF_FOUR = FENCE_CORPUS[:3]


def fence_exchanges(client: Client, out: dict) -> None:
    """Fence and rally up and back, then the refusals; the fence left empty."""
    for name, mission_type, corpus in (("fence", FENCE, FENCE_CORPUS), ("rally", RALLY, RALLY_CORPUS)):
        out[f"upload {name}"] = client.upload(corpus, mission_type)
        back = client.download(mission_type)
        out[f"{name} read-back"] = [(m.command, m.frame, round(m.param1, 3), m.x, m.y, round(m.z, 3), m.autocontinue)
                                    for m in back]
        out[f"sent -> read back ({name})"] = back
    out["upload of a 2-vertex polygon"] = client.upload(TWO_VERTICES, FENCE)
    out["upload of 3 vertices of 4"] = client.upload(THREE_OF_FOUR, FENCE)
    out["fence cleared"] = client.upload([], FENCE)


def session(client_class, url: str, script) -> dict:
    """One scripted session with a fresh client on ``url``; the autopilot's answers."""
    client = client_class(url)
    try:
        return script(client)
    finally:
        client.close()


def assert_table_holds(corpus, read_back, storage, mission_type: int = 0) -> None:
    """What the real autopilot gave back for ``corpus`` is what ``executive.autopilots.storage`` predicts."""
    sent = [MissionItem(c, f, *map(float, p), x, y, float(z), mission_type=mission_type) for c, f, p, x, y, z in corpus]
    got = [MissionItem.from_message(m) for m in read_back]
    mismatch = compare_readback(sent, got, storage)
    assert mismatch is None, f"{storage.name} no longer keeps what mission_storage says: {mismatch}"


def assert_simulator_matches(real: dict, simulated: dict, known: dict[str, str], who: str, first_item: int) -> None:
    """Every answer the same, but for the ``known`` differences (each still there: else remove it)."""
    differences = {k: (real[k], simulated[k]) for k in real
                   if not k.startswith("sent -> read back") and real[k] != simulated[k]}
    if "read-back" in differences:  # say which item, not the whole list
        r, s = differences.pop("read-back")
        for i, (a, b) in enumerate(zip(r, s), start=first_item):
            if a != b:
                differences[f"read-back item {i}"] = (a, b)
    new = {k: v for k, v in differences.items() if k not in known}
    assert new == {}, f"the simulator differs from {who} (real, simulated): " + repr(new)
    gone = set(known) - set(differences)
    assert not gone, f"listed as different but now the same (remove from the known differences): {gone}"


def exchanges(client: Client) -> dict:
    """The scripted session; returns the autopilot's answers."""
    out: dict = {}
    client.wait_standby()
    out["upload corpus"] = client.upload(CORPUS)
    back = client.download()
    out["read-back"] = [(m.command, m.frame, (m.param1, m.param2, m.param3, m.param4), m.x, m.y, round(m.z, 3))
                        for m in back[1:]]
    out["home slot"] = (back[0].command, back[0].frame)
    out["home altitude"] = round(back[0].z, 1)
    out["sent -> read back"] = back
    for cmd in UNSUPPORTED:
        out[f"unsupported {cmd}"] = client.upload([HOME_ITEM, (cmd, 2, (0, 0, 1, 0), 0, 0, 0.0)])
    out["SET_MODE ack"] = client.set_mode_message("STABILIZE")
    from executive.sim.parameters import DEFAULTS
    for name in DEFAULTS:
        out[f"param {name}"] = client.get_param(name)
    out["PARAM_SET answered"] = client.set_param("BATT_LOW_MAH", 0)
    fence_exchanges(client, out)
    # A short flight: until the position estimate GUIDED is refused; then take-off, two waypoints, RTL.
    end = time.monotonic() + 60
    while client.command(M.MAV_CMD_DO_SET_MODE, M.MAV_MODE_FLAG_CUSTOM_MODE_ENABLED, 4) != M.MAV_RESULT_ACCEPTED:
        assert time.monotonic() < end, "GUIDED never accepted"
        time.sleep(0.5)
    flight = [HOME_ITEM, (22, 3, (0, 0, 0, 0), 0, 0, 10.0), (16, 3, (0, 0, 0, 0), LAT + 2500, LON, 10.0),
              (16, 3, (0, 0, 0, 0), LAT + 2500, LON + 3000, 10.0), (20, 2, (0, 0, 0, 0), 0, 0, 0.0)]
    out["upload flight"] = client.upload(flight)
    for msg_id in (M.MAVLINK_MSG_ID_MISSION_CURRENT, M.MAVLINK_MSG_ID_EXTENDED_SYS_STATE):
        client.command(M.MAV_CMD_SET_MESSAGE_INTERVAL, msg_id, 200000)
    end = time.monotonic() + 30
    while client.command(M.MAV_CMD_COMPONENT_ARM_DISARM, 1) != M.MAV_RESULT_ACCEPTED:
        assert time.monotonic() < end, "never armed"
        time.sleep(0.5)
    out["AUTO"] = client.command(M.MAV_CMD_DO_SET_MODE, M.MAV_MODE_FLAG_CUSTOM_MODE_ENABLED, 3)
    out["MISSION_START"] = client.command(M.MAV_CMD_MISSION_START, 0, 0)
    current, reached, landed = [], [], []
    end = time.monotonic() + 120
    while time.monotonic() < end:
        m = client.recv(["MISSION_CURRENT", "MISSION_ITEM_REACHED", "EXTENDED_SYS_STATE", "HEARTBEAT"], 0.5)
        if m is None:
            continue
        kind = m.get_type()
        if kind == "MISSION_CURRENT" and (not current or current[-1] != m.seq):
            current.append(m.seq)
        elif kind == "MISSION_ITEM_REACHED" and m.seq not in reached:
            reached.append(m.seq)
        elif kind == "EXTENDED_SYS_STATE" and (not landed or landed[-1] != m.landed_state):
            landed.append(m.landed_state)
        elif kind == "HEARTBEAT" and reached and not m.base_mode & M.MAV_MODE_FLAG_SAFETY_ARMED:
            break
    out["MISSION_CURRENT"] = [s for s in current if s >= 1][:4]
    out["MISSION_ITEM_REACHED"] = reached
    out["landed states"] = [s for s in landed if s != M.MAV_LANDED_STATE_UNDEFINED][-1:]
    return out


def test_simulator_answers_as_arducopter_does(arducopter, make_sim):
    real = session(Client, arducopter.url, exchanges)
    sim = make_sim(speedup=10, boot_s=3.0, prearm_s=5.0, gps_delay_s=20.0)
    simulated = session(Client, sim_url(sim), exchanges)

    # The executive's own table, held to the real thing: what ArduCopter gave back is what it predicts.
    assert_table_holds(CORPUS, real["sent -> read back"], ARDUPILOT)
    assert_table_holds(FENCE_CORPUS, real["sent -> read back (fence)"], ARDUPILOT, FENCE)
    assert_table_holds(RALLY_CORPUS, real["sent -> read back (rally)"], ARDUPILOT, RALLY)
    assert_simulator_matches(real, simulated, KNOWN_DIFFERENCES, "ArduCopter SITL", first_item=1)
    assert real["upload corpus"] == M.MAV_MISSION_ACCEPTED
    assert all(real[f"unsupported {c}"] == M.MAV_MISSION_UNSUPPORTED for c in UNSUPPORTED)


def test_500_items_upload_and_read_back_equal_through_the_executive(autopilot, connect):
    from executive.autopilots.registry import flavour_of
    from executive.mavlink.mission_transfer import TransferResult, TransferTimeouts
    from executive.vehicle.mavlink_vehicle import Vehicle
    link = connect(autopilot.url, link_timeout_s=5)
    v = Vehicle(link)
    end = time.monotonic() + 30
    while link.store.snapshot().system_status != M.MAV_STATE_STANDBY and time.monotonic() < end:
        time.sleep(0.05)
    items = [MissionItem(16, 0, x=LAT, y=LON)]
    for i in range(498):
        items.append(MissionItem.at(M.MAV_CMD_NAV_WAYPOINT, LAT / 1e7 + 1e-5 * (i % 50), LON / 1e7 + 1e-5 * (i // 50),
                                    20 + (i % 7) * 1.37, param1=i % 4 + 0.5, param2=2.0))
    items.append(MissionItem(M.MAV_CMD_NAV_RETURN_TO_LAUNCH, frame=M.MAV_FRAME_MISSION))
    up = v.upload_mission(items, TransferTimeouts())
    while not up.finished:
        time.sleep(0.01)
    assert up.outcome is TransferResult.ACCEPTED, up.outcome
    down = v.download_mission()
    while not down.finished:
        time.sleep(0.01)
    assert down.ok and len(down.items) == 500
    storage = flavour_of(link.mav_autopilot, link.vehicle_type).storage
    assert storage.name == ("ArduPilot" if autopilot.kind == "arducopter" else "PX4")
    assert compare_readback(items, down.items, storage) is None
    # and the comparison still sees a wrong item among the 500
    wrong = list(down.items)
    wrong[250] = MissionItem(wrong[250].command, wrong[250].frame, wrong[250].param1, 0, 0, 0,
                             wrong[250].x + 10, wrong[250].y, wrong[250].z)
    assert str(compare_readback(items, wrong, storage)).startswith("item 250 (NAV_WAYPOINT): latitude")


# -- PX4 -----------------------------------------------------------------------------
PX4_CORPUS = [
    (22, 3, (15, 0, 0, 0), LAT, LON, 10.0),                     # NAV_TAKEOFF, GLOBAL_RELATIVE_ALT; pitch 15
    (16, 3, (2.5, 2.7, 0, 45), LAT + 1000, LON + 1000, 25.123),  # hold, acceptance, pass, yaw; float altitude
    (16, 6, (0, 0, 0, 0), LAT + 2000, LON, 25.0),                # already _INT
    (16, 0, (0, 0, 0, 0), LAT + 2000, LON + 2000, 35.0),         # GLOBAL (AMSL)
    (2000, 2, (0, 0, 1, 0), 0, 0, 0.0),                         # IMAGE_START_CAPTURE, one image
    (203, 2, (0, 0, 0, 0), 1, 0, 0.0),                          # DO_DIGICAM_CONTROL, shoot
    (19, 3, (5, 0, 0, 0), LAT, LON + 1000, 20.0),               # NAV_LOITER_TIME 5 s
    (211, 2, (1, 1, 0, 0), LAT + 1, LON, 0.0),                  # DO_GRIPPER, with an x no float32 holds
    (20, 2, (0, 0, 0, 0), 0, 0, 0.0),                           # RETURN_TO_LAUNCH
]
# Items PX4 refuses in a mission (found uploading QGroundControl's own files).
PX4_REFUSED = [
    (18, 3, (1, 0, 0, 0), LAT, LON, 10.0),                      # NAV_LOITER_TURNS
    (115, 2, (90, 0, 1, 0), 0, 0, 0.0),                         # CONDITION_YAW
    (22, 2, (0, 0, 0, 0), LAT, LON, 10.0),                      # NAV_TAKEOFF in frame 2 (MISSION)
]
LOITER_TIME_SEQ = 6  # in the flight below
PX4_KNOWN_DIFFERENCES: dict[str, str] = {}
PX4_NOT_COMPARED = {
    "timing": "sequences, not times: SIH and the simulator fly at different speeds, and PX4's stream rates are "
              "in simulated time (lockstep) where the simulator's are in wall time.",
    "arming before readiness": "PX4 SITL at speed-up 10 is past its ~4 s (simulated) arming refusal within half "
                               "a second of wall time; tests/executive/sim/test_px4.py covers the simulator's refusal.",
    "POSCTL": "PX4 SITL refused POSCTL without an RC on its API link (../shared/px4-sitl/README.md) but accepted "
              "it here, with a ground station sending HEARTBEATs on its GCS link (and then refused to arm in it); "
              "the simulator refuses it, as the executive never asks for it.",
    "current flag of a read-back item": "PX4 SITL read seq 0 back with current 1 in one run and 0 in the next, "
                                        "both fresh vehicles with the same exchanges.",
    "MISSION_ITEM_REACHED of the LOITER_TIME item": "PX4 SITL reported the flight's LOITER_TIME (seq 6) only as "
                                                    "the RTL after it (7) in some runs ([0, 1, 2, 5, 7], also in "
                                                    "../shared/px4-sitl/README.md) and as 6 and 7 in another; "
                                                    "every other reached seq is compared.",
    "how often each reached seq is repeated": "about ten times, 1 s apart, on SITL; under load some came fewer "
                                              "than three times: only the take-off's repeats are compared.",
    "mode after disarming": "PX4 SITL showed AUTO.LOITER after the landing at 1x and AUTO.MISSION at 5x and 10x "
                            "(../shared/px4-sitl/README.md); modes are compared up to the disarm.",
}


class Px4Client(Client):
    def mode_acks(self, main: int, sub: int) -> list[int]:
        """DO_SET_MODE (PX4's params: base, main, sub); every COMMAND_ACK within half a second."""
        self.conn.mav.command_long_send(self.ts, self.tc, M.MAV_CMD_DO_SET_MODE, 0, 1, main, sub, 0, 0, 0, 0)
        acks = []
        end = time.monotonic() + 0.5
        while time.monotonic() < end:
            m = self.recv("COMMAND_ACK", end - time.monotonic(), lambda m: m.command == M.MAV_CMD_DO_SET_MODE)
            if m is not None:
                acks.append(m.result)
        return acks

    def px4_mode(self) -> str:
        hb = self.recv("HEARTBEAT", 3, lambda m: m.get_srcComponent() == 1)
        return _px4_mode_name(hb.custom_mode)


def _px4_mode_name(custom_mode: int) -> str:
    main, sub = (custom_mode >> 16) & 0xFF, (custom_mode >> 24) & 0xFF
    for name, (_, m, s) in mavutil.px4_map.items():
        if m == main and (s == sub or m != 4):
            return name
    return f"{main}.{sub}"


def px4_exchanges(client: Px4Client) -> dict:
    out: dict = {}
    client.wait_standby()
    hb = client.recv("HEARTBEAT", 3, lambda m: m.get_srcComponent() == 1 and m.system_status == M.MAV_STATE_STANDBY)
    out["identity"] = (hb.autopilot, hb.type, hb.base_mode, _px4_mode_name(hb.custom_mode), hb.system_status)
    kinds = set()
    client.conn.mav.mission_count_send(client.ts, client.tc, len(PX4_CORPUS), 0)
    while True:
        m = client.recv(["MISSION_REQUEST", "MISSION_REQUEST_INT", "MISSION_ACK"], 3)
        assert m is not None, "upload stalled"
        if m.get_type() == "MISSION_ACK":
            out["upload corpus"] = m.type
            break
        kinds.add(m.get_type())
        cmd, frame, p, x, y, z = PX4_CORPUS[m.seq]
        client.conn.mav.mission_item_int_send(client.ts, client.tc, m.seq, frame, cmd, 0, 1, *p, x, y, z, 0)
    out["requests"] = sorted(kinds)
    back = client.download()
    out["items read back"] = len(back)
    out["read-back"] = [(m.command, m.frame, tuple(round(v, 4) for v in (m.param1, m.param2, m.param3, m.param4)),
                         m.x, m.y, round(m.z, 3), m.autocontinue) for m in back]
    out["sent -> read back"] = back
    for cmd, frame, *rest in PX4_REFUSED:
        out[f"upload of {cmd} in frame {frame} alone"] = client.upload([(cmd, frame, *rest)])
    for name in ("SIM_BAT_DRAIN", "SIM_BAT_MIN_PCT", "MIS_TAKEOFF_ALT", "GF_ACTION", "GF_MAX_HOR_DIST",
                 "GF_MAX_VER_DIST", "RTL_TYPE"):
        got = client.get_param(name)
        out[f"param {name}"] = None if got is None else round(got, 3)
    fence_exchanges(client, out)
    # PX4 answers DO_SET_MODE from two threads: ACCEPTED, then the result. On a loaded 2-core CI machine the
    # refusal once came first ([1, 0]), so the pair is compared as a set; the executive handles both orders.
    out["DO_SET_MODE LOITER acks (either order)"] = sorted(client.mode_acks(4, 3))
    out["DO_SET_MODE AUTO.99 acks (either order)"] = sorted(client.mode_acks(4, 99))
    out["mode after refusals"] = client.px4_mode()
    flight = [(22, 3, (0, 0, 0, 0), LAT, LON, 10.0), (16, 3, (0, 0, 0, 0), LAT + 2500, LON, 10.0),
              (16, 3, (0, 0, 0, 0), LAT + 2500, LON + 3000, 10.0), (16, 3, (0, 0, 0, 0), LAT, LON + 3000, 10.0),
              (203, 2, (0, 0, 0, 0), 1, 0, 0.0), (2000, 2, (0, 0, 1, 0), 0, 0, 0.0),
              (19, 3, (2, 0, 0, 0), LAT, LON, 10.0), (20, 2, (0, 0, 0, 0), 0, 0, 0.0)]
    out["upload flight"] = client.upload(flight)
    end = time.monotonic() + 30
    while client.command(M.MAV_CMD_COMPONENT_ARM_DISARM, 1) != M.MAV_RESULT_ACCEPTED:
        assert time.monotonic() < end, "never armed"
        time.sleep(0.2)
    client.conn.mav.command_long_send(client.ts, client.tc, M.MAV_CMD_DO_SET_MODE, 0, 1, 4, 4, 0, 0, 0, 0)
    current, reached, modes, states, landed, acks = [], {}, [], [], [], []
    end = time.monotonic() + 150
    while time.monotonic() < end:
        m = client.recv(["MISSION_CURRENT", "MISSION_ITEM_REACHED", "EXTENDED_SYS_STATE", "HEARTBEAT",
                         "COMMAND_ACK"], 0.5)
        if m is None:
            continue
        kind = m.get_type()
        if kind == "COMMAND_ACK" and m.command == M.MAV_CMD_DO_SET_MODE:
            acks.append(m.result)
        elif kind == "MISSION_CURRENT":
            if not current or current[-1] != m.seq:
                current.append(m.seq)
            if not states or states[-1] != m.mission_state:
                states.append(m.mission_state)
        elif kind == "MISSION_ITEM_REACHED":
            reached[m.seq] = reached.get(m.seq, 0) + 1
        elif kind == "EXTENDED_SYS_STATE" and (not landed or landed[-1] != m.landed_state):
            landed.append(m.landed_state)
        elif kind == "HEARTBEAT" and m.get_srcComponent() == 1:
            if not m.base_mode & M.MAV_MODE_FLAG_SAFETY_ARMED and reached:
                break
            name = _px4_mode_name(m.custom_mode)
            if not modes or modes[-1] != name:
                modes.append(name)
    out["MISSION acks"] = acks
    out["MISSION_CURRENT"] = current
    out["MISSION_ITEM_REACHED"] = sorted(set(reached) - {LOITER_TIME_SEQ})
    out["take-off reported again and again"] = reached.get(0, 0) >= 3
    # PX4 ends the mission at its RTL item by way of HOLD ("Mission finished, loitering", then "Returning to
    # launch"): a heartbeat may fall in between or not, as the machine's load has it (seen both ways on 2 cores).
    out["modes while armed"] = [m for i, m in enumerate(modes) if not (
        m == "LOITER" and modes[i - 1:i] == ["MISSION"] and modes[i + 1:i + 2] == ["RTL"])]
    out["mission_state"] = [s for s in states if s in (3, 5)][-1:]
    out["landed states"] = landed[-1:]
    return out


def test_simulator_answers_as_px4_does(px4, make_sim):
    real = session(Px4Client, px4.gcs_url, px4_exchanges)
    sim = make_sim(speedup=10, autopilot="px4", boot_s=1.0, prearm_s=4.0, gps_delay_s=2.0, cruise_mps=5.0)
    simulated = session(Px4Client, sim_url(sim), px4_exchanges)

    # The executive's PX4 table held to the real PX4: what it gave back is what mission_storage predicts.
    from executive.autopilots.px4 import STORAGE as PX4
    assert_table_holds(PX4_CORPUS, real["sent -> read back"], PX4)
    assert_table_holds(FENCE_CORPUS, real["sent -> read back (fence)"], PX4, FENCE)
    assert_table_holds(RALLY_CORPUS, real["sent -> read back (rally)"], PX4, RALLY)
    assert_simulator_matches(real, simulated, PX4_KNOWN_DIFFERENCES, "PX4 SITL", first_item=0)
