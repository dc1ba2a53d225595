"""The API document's telemetry: made without dataclasses.asdict, and the same as asdict's, key for key."""

import dataclasses
import json
import math

from executive.api.state import _telemetry
from executive.mavlink.snapshot import Snapshot
from executive.tree.flight_log import jsonable


def test_the_telemetry_section_is_asdicts_in_its_order_with_tuples_as_lists_and_no_infinity():
    t = Snapshot.of({"time": 12.5, "link_ok": True, "heartbeat_age_s": math.inf, "armed": True, "lat_deg": -30.07,
                     "alt_rel_m": 0.2, "mission_reached": (1, 2, 3), "last_command_ack": (400, 0),
                     "statustext": ("PreArm: GPS", "Flight plan received"), "battery_current_a": math.nan,
                     "mode": "AUTO"})
    made = _telemetry(t)
    expected = {**jsonable(dataclasses.asdict(t)), "on_ground": t.on_ground}
    assert list(made) == list(expected) and made == {**expected, "battery_current_a": None}
    assert made["heartbeat_age_s"] is None and made["mission_reached"] == [1, 2, 3]
    assert json.dumps(made, allow_nan=False) == json.dumps(expected | {"battery_current_a": None}, allow_nan=False)
    assert _telemetry(Snapshot()) == {**jsonable(dataclasses.asdict(Snapshot())), "on_ground": True}
