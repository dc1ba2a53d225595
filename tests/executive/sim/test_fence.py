"""The simulator's own fence, held to what ArduCopter and PX4 SITL do: the fence and rally points stored as each
keeps them, and a breach in flight met with the fence parameter's action."""

from __future__ import annotations

from types import SimpleNamespace

from pymavlink.dialects.v20 import ardupilotmega as M

from executive.sim import px4, storage
from executive.sim.fence import FenceWatch
from executive.sim.items import Item
from executive.sim.vehicle_model import Config, VehicleModel

FENCE, RALLY = M.MAV_MISSION_TYPE_FENCE, M.MAV_MISSION_TYPE_RALLY
HOME = (-30.0720, -51.1200)


def _fields(cmd, lat, lon, z=0.0, p1=0.0, frame=M.MAV_FRAME_GLOBAL_INT):
    return {"command": cmd, "frame": frame, "param1": p1, "param2": 0.0, "param3": 0.0, "param4": 0.0,
            "x": round(lat * 1e7), "y": round(lon * 1e7), "z": z}


def test_fence_and_rally_are_stored_as_each_autopilot_keeps_them():
    circle = _fields(M.MAV_CMD_NAV_FENCE_CIRCLE_INCLUSION, *HOME, p1=150.37)
    rally = _fields(M.MAV_CMD_NAV_RALLY_POINT, *HOME, z=25.37, frame=M.MAV_FRAME_GLOBAL_RELATIVE_ALT_INT)
    _, ap = storage.store_fence_or_rally(circle, 0, FENCE)
    _, ap_rally = storage.store_fence_or_rally(rally, 0, RALLY)
    assert (ap.frame, ap.param1, ap.autocontinue) == (M.MAV_FRAME_GLOBAL, 150.0, 0)
    assert (ap_rally.frame, ap_rally.z) == (M.MAV_FRAME_GLOBAL_RELATIVE_ALT, 25.0)
    _, p = px4.store_fence_or_rally(circle, 0, FENCE)
    _, p_rally = px4.store_fence_or_rally(rally, 0, RALLY)
    assert (p.frame, round(p.param1, 2)) == (M.MAV_FRAME_GLOBAL_INT, 150.37)
    assert (p_rally.frame, round(p_rally.z, 2), p_rally.autocontinue) == (M.MAV_FRAME_GLOBAL_RELATIVE_ALT_INT, 25.37, 1)
    # A waypoint is no fence item.
    assert storage.store_fence_or_rally(_fields(M.MAV_CMD_NAV_WAYPOINT, *HOME), 0, FENCE)[0] == \
        M.MAV_MISSION_UNSUPPORTED


def _polygon(count: int, given: int) -> list[Item]:
    corners = [(-30.071, -51.121), (-30.073, -51.121), (-30.073, -51.119), (-30.071, -51.119)]
    return [storage.store_fence_or_rally(_fields(M.MAV_CMD_NAV_FENCE_POLYGON_VERTEX_INCLUSION, *c, p1=count),
                                         n, FENCE)[1] for n, c in enumerate(corners[:given])]


def test_a_short_polygon_is_refused_as_each_sitl_refused_it():
    assert storage.fence_problem(_polygon(4, 4)) is None
    assert storage.fence_problem(_polygon(2, 2)) == M.MAV_MISSION_ERROR
    assert storage.fence_problem(_polygon(4, 3)) == M.MAV_MISSION_ERROR  # ArduCopter: fewer than declared
    assert px4.fence_problem(_polygon(4, 3)) is None  # PX4 took it
    assert px4.fence_problem(_polygon(2, 2)) == M.MAV_MISSION_ERROR


def _flying(personality: str, **params: float) -> SimpleNamespace:
    m = VehicleModel(Config(), personality=personality)
    m.home = (*HOME, 70.0)
    m.t, m.armed, m.alt, m.mode = 60.0, True, 30.0, "AUTO"  # past the GPS delay: positions held
    m.landed_state = M.MAV_LANDED_STATE_IN_AIR
    m.params.update(params)
    texts: list[str] = []
    return SimpleNamespace(model=m, server=SimpleNamespace(stores={FENCE: _polygon(4, 4)}),
                           text=lambda t, severity=0: texts.append(t), texts=texts)


def test_arducopter_enforces_its_fence_only_when_enabled_and_once_per_breach():
    sim = _flying("ardupilot")
    watch = FenceWatch()
    sim.model.lat = -30.0800  # outside the polygon, 890 m from home
    watch.check(sim)
    assert sim.model.mode == "AUTO"  # FENCE_ENABLE 0 (ArduCopter's default): nothing
    sim.model.params["FENCE_ENABLE"] = 1.0
    watch.check(sim)
    assert sim.model.mode == "RTL" and sim.texts == ["Fence Breached"]
    watch.check(sim)
    assert sim.texts == ["Fence Breached"]


def test_px4_acts_by_gf_action_and_its_distances():
    sim = _flying("px4", GF_ACTION=5.0, GF_MAX_VER_DIST=25.0)
    sim.server.stores[FENCE] = []
    FenceWatch().check(sim)
    assert sim.model.mode == "LAND" and sim.texts == ["Geofence violated"]


def test_rtl_ends_at_the_nearest_of_home_and_the_rally_points():
    m = VehicleModel(Config(), personality="ardupilot")
    m.home = (*HOME, 70.0)
    m.rally = [(-30.0750, -51.1200)]
    m.t, m.armed, m.alt, m.lat, m.lon = 60.0, True, 30.0, -30.0745, -51.1200
    m.landed_state = M.MAV_LANDED_STATE_IN_AIR
    m.set_mode("RTL")
    for _ in range(2000):
        m.step(0.1)
        if not m.flying and m.alt <= 0.0:
            break
    assert abs(m.lat - -30.0750) < 1e-5 and abs(m.lon - -51.1200) < 1e-5


def test_px4_keeps_a_rally_points_frame_and_reads_it_back_by_its_altitude_as_px4_sitl_did():
    # Measured on PX4 1.17 SITL: sent in 3 or 6, read back 6 by MISSION_REQUEST_INT and 3 by MISSION_REQUEST;
    # sent in 0 or 5: 5 and 0. Its RTL reads the frame kept: only 0 and 3 (tests/sitl/test_rally.py).
    for sent, as_int, as_float in ((3, 6, 3), (6, 6, 3), (0, 5, 0), (5, 5, 0)):
        _, kept = px4.store_fence_or_rally(_fields(M.MAV_CMD_NAV_RALLY_POINT, *HOME, z=20.0, frame=sent), 0, RALLY)
        assert kept.frame == sent
        assert (px4.read_frame(kept.frame, True), px4.read_frame(kept.frame, False)) == (as_int, as_float)
    places, unread = px4.rtl_places([_rally(-30.0740, 3), _rally(-30.0750, 6), _rally(-30.0760, 0)])
    assert places == [(-30.0740, HOME[1]), (-30.0760, HOME[1])] and unread == 1


def _rally(lat, frame):
    return Item(0, frame, M.MAV_CMD_NAV_RALLY_POINT, 0, 1, 0, 0, 0, 0, round(lat * 1e7), round(HOME[1] * 1e7),
                20.0, RALLY)


def test_px4s_rtl_takes_the_closest_rally_point_more_than_10_m_from_home_and_2_m_closer_than_home():
    here = (-30.0745, HOME[1])  # 556 m south of home
    assert px4.rtl_destination(here, HOME, [(-30.0750, HOME[1])]) == (-30.0750, HOME[1])
    assert px4.rtl_destination(here, HOME, [(-30.07205, HOME[1])]) == HOME  # 5.6 m from home: not a rally point
    middle = (-30.07325, HOME[1])  # 139 m from home and from -30.0745
    one_m_closer, three_m_closer = (-30.0745 + 1 / 111195, HOME[1]), (-30.0745 + 3 / 111195, HOME[1])
    assert px4.rtl_destination(middle, HOME, [one_m_closer]) == HOME
    assert px4.rtl_destination(middle, HOME, [three_m_closer]) == three_m_closer
