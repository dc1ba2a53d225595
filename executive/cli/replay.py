"""bt-exec replay: a flight's timeline from its log."""

from __future__ import annotations

import argparse
import json
import logging
import sys
from pathlib import Path
from typing import Any

from executive.cli.options import (
    verbosity,
)
from executive.tree.outcome import EXIT_BAD_INPUT, EXIT_COMPLETED

log = logging.getLogger("bt_exec")


NAME = "replay"


def add_parser(sub: Any) -> argparse.ArgumentParser:
    p: argparse.ArgumentParser = sub.add_parser(
        NAME, help="the timeline of a flight from its --log file", allow_abbrev=False)
    p.add_argument("log", metavar="LOG.jsonl")
    p.add_argument("--json", action="store_true", help="print it as one JSON object")
    verbosity(p)
    return p


def run(args: argparse.Namespace) -> int:
    from executive.review.replay import ReplayError, as_json, timeline
    try:
        if args.json:
            print(json.dumps(as_json(Path(args.log))))
            return EXIT_COMPLETED
        header, events, summary = timeline(Path(args.log))
    except ReplayError as exc:
        print(f"bt-exec: {exc}", file=sys.stderr)
        return EXIT_BAD_INPUT
    if header:
        print(f"{header.get('mission')}: {header.get('pois_source')}")
    for event in events:
        print(event.line())
    if summary is None:
        print("(no summary: the run did not end, or its log was cut short)")
    return EXIT_COMPLETED
