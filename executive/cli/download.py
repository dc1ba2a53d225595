"""bt-exec download: the mission on board (and into a .plan its fence and rally points), into a QGC WPL or a .plan
file."""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path
from typing import Any

from pymavlink.dialects.v20 import ardupilotmega as mavlink

from executive.autopilots.identity import Autopilot
from executive.cli.connection import (
    finished,
    open_for_transfer,
    rounded,
)
from executive.cli.options import (
    connection_options,
    signing_option,
    verbosity,
)
from executive.cli.paths import unwritable
from executive.tree.outcome import EXIT_ABORTED, EXIT_BAD_INPUT, EXIT_COMPLETED, EXIT_NO_LINK
from executive.vehicle.mavlink_vehicle import Vehicle

NAME = "download"


def add_parser(sub: Any) -> argparse.ArgumentParser:
    p: argparse.ArgumentParser = sub.add_parser(NAME, help="download the mission", allow_abbrev=False)
    p.add_argument("-o", "--output", required=True, metavar="FILE.waypoints|FILE.plan",
                   help="QGC WPL 110 (.waypoints, .txt) or QGroundControl plan (.plan)")
    connection_options(p)
    signing_option(p)
    p.add_argument("--json", action="store_true", help="print the result as one JSON object")
    verbosity(p)
    return p


def run(args: argparse.Namespace) -> int:
    from executive.cli.fence_transfer import download_fence
    from executive.mission.files import WRITERS, SourceItem, write_mission_file
    if Path(args.output).suffix.lower() not in WRITERS:
        print(f"bt-exec: {args.output}: expected a name ending {', '.join(WRITERS)}", file=sys.stderr)
        return EXIT_BAD_INPUT
    problem = unwritable(args.output, "-o")
    if problem:
        print(f"bt-exec: {problem}", file=sys.stderr)
        return EXIT_BAD_INPUT
    link = open_for_transfer(args)
    if link is None:
        return EXIT_NO_LINK
    try:
        vehicle = Vehicle(link)
        down = finished(vehicle.download_mission())
        fence, rally, notes = download_fence(vehicle) if down.ok else ((), (), [])
        autopilot, flavour, home_now = vehicle.autopilot, vehicle.flavour, link.store.snapshot().home
    finally:
        link.close()
    if not down.ok:
        print(f"download failed: {down.outcome}", file=sys.stderr)
        return EXIT_ABORTED
    items = [SourceItem.from_mission_item(it) for it in down.items]
    home = None
    if flavour.storage.home_slot and items:
        home, items = items[0], items[1:]  # ArduPilot's seq 0 is home
    elif home_now is not None:
        home = SourceItem(mavlink.MAV_CMD_NAV_WAYPOINT, mavlink.MAV_FRAME_GLOBAL,
                          (0.0, 0.0, 0.0, 0.0, home_now[0], home_now[1], 0.0))
    fmt = write_mission_file(args.output, items, home, (autopilot or Autopilot.ANY).to_build_for(), fence, rally)
    if not fmt.keeps_fence and (fence or rally):
        notes.append(f"{len(fence)} fence shapes and {len(rally)} rally points not written: {fmt.title} holds the "
                     f"mission only (-o FILE.plan writes all three)")
    if args.json:
        print(json.dumps({"result": str(down.outcome), "items": len(down.items), "seconds": rounded(down.seconds),
                          "file": args.output, "fence_shapes": len(fence), "rally_points": len(rally),
                          "notes": notes}))
    else:
        print(f"{len(down.items)} items, {len(fence)} fence shapes and {len(rally)} rally points written to "
              f"{args.output}")
        for note in notes:
            print(f"note: {note}", file=sys.stderr)
    return EXIT_COMPLETED
