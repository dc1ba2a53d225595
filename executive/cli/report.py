"""bt-exec report: one self-contained HTML file of a flight."""

from __future__ import annotations

import argparse
import sys
from pathlib import Path
from typing import Any

from executive.cli.options import (
    verbosity,
)
from executive.cli.paths import unwritable
from executive.tree.outcome import EXIT_BAD_INPUT, EXIT_COMPLETED

NAME = "report"


def add_parser(sub: Any) -> argparse.ArgumentParser:
    p: argparse.ArgumentParser = sub.add_parser(
        NAME, help="a self-contained HTML report of a flight from its --log (and --tlog)", allow_abbrev=False)
    p.add_argument("log", metavar="LOG.jsonl")
    p.add_argument("--tlog", metavar="FILE.tlog", help="the flight's telemetry log, for the track at full rate")
    p.add_argument("-o", "--output", required=True, metavar="report.html")
    verbosity(p)
    return p


def run(args: argparse.Namespace) -> int:
    from executive.review.replay import ReplayError
    from executive.review.report import ReportError, write_report
    problem = unwritable(args.output, "-o")
    if problem:
        print(f"bt-exec: {problem}", file=sys.stderr)
        return EXIT_BAD_INPUT
    try:
        flight = write_report(Path(args.log), Path(args.output), Path(args.tlog) if args.tlog else None)
    except (ReplayError, ReportError) as exc:
        print(f"bt-exec: {exc}", file=sys.stderr)
        return EXIT_BAD_INPUT
    print(f"{args.output}: report of {args.log} ({(flight.summary or {}).get('result', 'no result')})")
    return EXIT_COMPLETED
