"""bt-exec render: a mission's or a tree file's tree drawn with graphviz."""

from __future__ import annotations

import argparse
import sys
from pathlib import Path
from typing import Any

from executive.cli.inputs import leaves, report_problems
from executive.cli.options import (
    verbosity,
)
from executive.cli.paths import unwritable
from executive.flight.mission_file import Mission, load_any
from executive.schema.yaml_source import Problems
from executive.tree.outcome import EXIT_BAD_INPUT, EXIT_COMPLETED

NAME = "render"


def add_parser(sub: Any) -> argparse.ArgumentParser:
    p: argparse.ArgumentParser = sub.add_parser(
        NAME, help="draw a mission's (or a tree file's) tree with graphviz", allow_abbrev=False)
    p.add_argument("file", help="mission or tree YAML, or a fleet file (one diagram per vehicle: OUT-NAME.svg)")
    p.add_argument("-o", "--output", required=True, metavar="OUT.svg|png|pdf|dot")
    p.add_argument("--at", metavar="LOG.jsonl[:TICK]",
                    help="colour every node by its status at that tick of a --log file (default: the last)")
    verbosity(p)
    return p


def run(args: argparse.Namespace) -> int:
    from executive.review.render import RenderError, diagram, statuses_at
    from executive.tree.loader.build import resolved
    try:
        registry = leaves()
    except Problems as exc:
        return report_problems(exc)
    problem = unwritable(args.output, "-o")
    if problem:
        print(f"bt-exec: {problem}", file=sys.stderr)
        return EXIT_BAD_INPUT
    from executive.fleet.file import is_fleet_file
    if is_fleet_file(args.file):
        from executive.cli.fleet_file import render as render_fleet
        return render_fleet(args)
    try:
        loaded = load_any(args.file, registry)
    except Problems as exc:
        return report_problems(exc)
    if isinstance(loaded, Mission):
        root = resolved(loaded.tree, loaded.parameters, registry)  # the mission's values filled in
        title, root_file = f"{loaded.name} ({loaded.path.name})", str(loaded.tree.path)
    else:
        root = loaded.root  # a tree file alone: its parameters shown as $name
        title, root_file = loaded.path.name, str(loaded.path)
    statuses = None
    try:
        if args.at:
            log_path, _, tick_text = args.at.rpartition(":") if args.at.rpartition(":")[2].isdigit() else (
                args.at, "", "")
            statuses, tick = statuses_at(Path(log_path), int(tick_text) if tick_text else None)
            title += f", tick {tick} of {Path(log_path).name}"
        fmt = diagram(root, registry, title, root_file, statuses).write(Path(args.output))
    except RenderError as exc:
        print(f"bt-exec: {exc}", file=sys.stderr)
        return EXIT_BAD_INPUT
    print(f"{args.output}: {fmt} of {args.file}")
    return EXIT_COMPLETED
