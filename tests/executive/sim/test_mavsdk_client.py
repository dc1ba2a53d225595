"""MAVSDK's MissionRaw client (an independent MAVLink implementation) against the simulator."""

import time

import pytest

from tests.conftest import read_trace

HOME_X, HOME_Y = -300720000, -511200000


@pytest.fixture
def mavsdk_for():
    from mavsdk import ComponentType, Configuration, Mavsdk
    made = []

    def make(sim):
        m = Mavsdk(Configuration.create_with_component_type(ComponentType.GROUND_STATION))
        m.add_any_connection(f"udpout://127.0.0.1:{sim.transport.address[1]}")
        system = m.first_autopilot(10.0)
        assert system is not None
        made.append(m)
        return system

    yield make
    for m in made:
        m.destroy()


def _plan(n):
    from mavsdk.plugins.mission_raw import MissionItem
    items = [MissionItem(0, 0, 16, 1, 1, 0, 0, 0, 0, 0, 0, 0, 0),
             MissionItem(1, 6, 22, 0, 1, 0, 0, 0, 0, 0, 0, 15, 0)]
    for seq in range(2, n - 1):
        items.append(MissionItem(seq, 6, 16, 0, 1, 0, 0, 0, 0, HOME_X - 400 * (seq % 4 + 1), HOME_Y + 300 * (seq % 3),
                                 15, 0))
    items.append(MissionItem(n - 1, 2, 20, 0, 1, 0, 0, 0, 0, 0, 0, 0, 0))
    return items


@pytest.mark.parametrize("n", [3, 500])
def test_mavsdk_uploads_reads_back_and_flies(make_sim, mavsdk_for, n):
    from mavsdk.plugins.action import Action
    from mavsdk.plugins.mission_raw import MissionRaw
    sim = make_sim(speedup=40 if n < 100 else 100, prearm_s=3, gps_delay_s=5)
    system = mavsdk_for(sim)
    mission = MissionRaw(system)
    items = _plan(n)
    mission.upload_mission(items)
    end = time.monotonic() + 10
    while sim.model.home is None and time.monotonic() < end:  # home reads 0/0 until the position estimate
        time.sleep(0.05)
    back = mission.download_mission()
    assert len(back) == n
    assert (back[0].x, back[0].y) == (HOME_X, HOME_Y)  # ArduPilot: seq 0 is home
    # As ArduCopter keeps them: frame 6 reads back as 3, RTL (no position) in frame 0.
    kept_frame = {6: 3, 2: 0}
    assert [(b.command, b.frame, b.x, b.y, b.z) for b in back[1:]] == \
        [(i.command, kept_frame[i.frame], i.x, i.y, i.z) for i in items[1:]]
    progress = []
    mission.subscribe_mission_progress(lambda p, _ud: progress.append(p.current))
    action = Action(system)
    end = time.monotonic() + 20
    while True:  # refused until the pre-arm checks pass
        try:
            action.arm()
            break
        except Exception:
            assert time.monotonic() < end
            time.sleep(0.2)
    mission.start_mission()
    end = time.monotonic() + 60
    while time.monotonic() < end and (sim.model.armed or not progress):
        time.sleep(0.1)
    assert not sim.model.armed
    events = read_trace(sim.trace_path)
    reached = {e["seq"] for e in events if e.get("event") == "item_reached"}
    assert reached == set(range(1, n))
    landed = [e for e in events if e.get("event") == "landed"]
    assert landed and abs(landed[-1]["lat"] * 1e7 - HOME_X) < 100 and abs(landed[-1]["lon"] * 1e7 - HOME_Y) < 100
