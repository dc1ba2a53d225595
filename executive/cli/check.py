"""bt-exec check: validate mission and tree files without connecting."""

from __future__ import annotations

import argparse
import sys
from pathlib import Path
from typing import Any

from executive.cli.flight import build_params
from executive.cli.inputs import leaves, report_problems
from executive.cli.options import (
    verbosity,
)
from executive.schema.yaml_source import Problems
from executive.tree.loader.mission_file import Mission, load_any
from executive.tree.outcome import EXIT_BAD_INPUT

NAME = "check"


def add_parser(sub: Any) -> argparse.ArgumentParser:
    p: argparse.ArgumentParser = sub.add_parser(NAME, help="validate mission or tree files", allow_abbrev=False)
    p.add_argument("files", nargs="+", metavar="FILE.yaml")
    verbosity(p)
    return p


def run(args: argparse.Namespace) -> int:
    code = 0
    registry = leaves()
    for path in args.files:
        if Path(path).suffix.lower() not in (".yaml", ".yml") and _is_poi_file(path):
            print(f"{path}: a PoI or mission file, not a mission or tree YAML: `bt-exec show {path}` reads and "
                  f"checks it; a mission flies it with pois: {{file: {Path(path).name}}}", file=sys.stderr)
            code = EXIT_BAD_INPUT
            continue
        try:
            loaded = load_any(path, registry)
        except Problems as exc:
            report_problems(exc)
            code = EXIT_BAD_INPUT
            continue
        kind = "mission" if isinstance(loaded, Mission) else "tree"
        print(f"{path}: ok ({kind})")
        if isinstance(loaded, Mission):
            for note in loaded.notes:
                print(f"note: {note}")
            for note in autopilot_notes(loaded):
                print(f"{path}: note: {note}")
    return code


def _is_poi_file(path: str) -> bool:
    from executive.mission.files import SUFFIXES
    return Path(path).suffix.lower() in SUFFIXES


def autopilot_notes(mission: Mission) -> list[str]:
    """What an autopilot will not keep of this mission as written (said at check, again at start)."""
    from executive.mission.builder import autopilot_notes
    params = build_params(mission)
    return autopilot_notes(params, mission.autopilot.to_build_for()) if params else []
