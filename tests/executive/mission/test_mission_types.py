"""MissionPlan's accounting of PoIs against what the autopilot said it reached."""

from executive.mavlink.mission_items import MissionItem
from executive.mission.progress import Progress
from executive.mission.types import MissionPlan

# Home 0, take-off 1, PoIs at 2, 3, 4, 5, RTL 6 (ArduCopter's numbering).
PLAN = MissionPlan(tuple(MissionItem(16) for _ in range(7)), (2, 3, 4, 5), 6, True)


def test_a_poi_reached_after_monitor_mission_was_halted_counts():
    # SITL campaign seed 40, flight 7: battery low at 24 % as the vehicle reached its fourth PoI; the emergency's
    # RTL halted MonitorMission before that MISSION_ITEM_REACHED came. The autopilot's word stands.
    progress = PLAN.progress((1, 2, 3, 4), 4)
    assert progress.reached == (1, 2, 3)
    final = PLAN.confirmed_late(progress, (1, 2, 3, 4, 5))
    assert final == Progress(4, 4, 4, (), (1, 2, 3, 4))


def test_an_unconfirmed_poi_heard_late_is_confirmed_and_nothing_unheard_is_added():
    progress = PLAN.progress((1, 2), 5)  # PoIs 2 and 3 passed while their ITEM_REACHED was lost
    assert progress.pois_unconfirmed == (2, 3)
    final = PLAN.confirmed_late(progress, (1, 2, 3))
    assert final.pois_unconfirmed == (3,) and final.reached == progress.reached == (1, 2, 3)
    assert PLAN.confirmed_late(progress, (1, 2)) is progress
