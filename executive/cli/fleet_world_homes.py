"""``bt-exec fleet`` with a fleet campaign's world's homes for its simulators (``world.json`` beside the fleet
file): how the process target of a fleet campaign (executive.campaign.fleet_process) runs it, as a subprocess."""

from __future__ import annotations

import json
import sys
from pathlib import Path
from typing import Any


def main(argv: list[str]) -> int:
    """``bt-exec fleet`` with the world's homes (``world.json`` beside the fleet file) for its simulators."""
    from executive.campaign.fleet_world import FleetWorld
    from executive.cli.main import main as bt_exec
    from executive.fleet import simulated
    world = FleetWorld.of_json(json.loads((Path(argv[0]).parent / "world.json").read_text()))
    homes = list(world.homes().values())

    def world_homes(n: int, home: Any, geofence: Any = None, spacing_m: float = 0.0) -> list[Any]:
        return homes[:n]

    simulated.simulated_homes = world_homes
    return bt_exec(["fleet", *argv])


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
