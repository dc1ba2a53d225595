"""bt-exec show: every item or PoI of a file, with where it came from."""

from __future__ import annotations

import argparse
import json
from pathlib import Path
from typing import Any

from executive.cli.inputs import leaves, report_problems
from executive.cli.options import (
    formats,
    verbosity,
)
from executive.flight.mission_file import load_mission
from executive.schema.counts import counted
from executive.schema.yaml_source import Problems
from executive.tree.outcome import EXIT_COMPLETED

NAME = "show"


def add_parser(sub: Any) -> argparse.ArgumentParser:
    p: argparse.ArgumentParser = sub.add_parser(
        NAME, help="print the items or PoIs of a file, each with where it came from", allow_abbrev=False)
    p.add_argument("file", help="a PoI or mission file of any format, or a mission YAML (its PoI file)")
    p.add_argument("--format", default="auto", choices=tuple(formats()), help="the file's format [auto]")
    p.add_argument("--json", action="store_true", help="print it as one JSON object")
    verbosity(p)
    return p


def run(args: argparse.Namespace) -> int:
    from executive.mission.files import document_as_json, read_mission_file
    path = Path(args.file)
    try:
        if path.suffix in (".yaml", ".yml"):
            document = load_mission(path, leaves()).document
            assert document is not None
        else:
            document = read_mission_file(path, args.format)
            empty = _nothing_to_fly(document)
            if empty:
                raise Problems(empty)
    except Problems as exc:
        from executive.cli.area import area_instead, show_area
        area = area_instead(path, exc)  # a bare area: described, not refused as PoIs
        return show_area(path, area, args.json) if area is not None else report_problems(exc)
    shown = document_as_json(document)
    if args.json:
        print(json.dumps(shown))
        return EXIT_COMPLETED
    items = shown.get("items")
    print(f"{path}: {document.format}, "
          + (f"{counted(len(document.items or ()), 'item')}, " if items is not None else "")
          + counted(len(document.pois), "PoI") + (f", {counted(len(document.fence), 'fence shape')}"
                                                  if document.fence else "")
          + (f", {counted(len(document.rally), 'rally point')}" if document.rally else ""))
    if document.home is not None:
        print("home  " + item_line(shown["home"]))  # type: ignore[arg-type]
    if isinstance(items, list):
        for item in items:
            print("      " + item_line(item))
    else:
        for p in shown["pois"]:  # type: ignore[attr-defined]
            extra = "".join(f" {k} {p[k]}" for k in ("alt", "hold_s", "name", "photo") if p[k] is not None)
            print(f"      {p['lat']:.7f} {p['lon']:.7f}{extra}  ({p['where']})")
    for shape in document.fence:
        print(f"fence {shape.label}  ({shape.where})")
    for rally in shown["rally"]:  # type: ignore[attr-defined]
        print("rally " + item_line(rally))
    for note in document.notes + document.poi_notes:
        print(f"note: {note}")
    return EXIT_COMPLETED


def _nothing_to_fly(document: Any) -> list[Any]:
    """check's errors for a file that holds nothing at all (a CSV of its header only): show refuses what check
    refuses, with the same words. A file with only a fence or rally points is still shown."""
    from executive.mission.files.checks import Limits, check_document
    from executive.mission.types import PoiUse
    if document.pois or document.items or document.fence or document.rally:
        return []
    return check_document(document, PoiUse.POIS, Limits())[0]


def item_line(item: dict[str, Any]) -> str:
    def n(v: float | None, fmt: str = "g") -> str:
        return "nan" if v is None else format(v, fmt)
    params = " ".join(n(v) for v in item["params"])
    where = item["where"].rsplit("/", 1)[-1]
    return (f"{item['name']:<22} {item['frame_name']:<25} {n(item['lat'], '.7f'):>12} {n(item['lon'], '.7f'):>13} "
            f"{n(item['alt']):>8}  [{params}]  ({where})")
