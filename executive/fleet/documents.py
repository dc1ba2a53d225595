"""Each vehicle's own mission file: the base mission's as written, with its connection, parameters, layer, tree and
its share of the work inline, every path made absolute so that the file loads from wherever it is written."""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path
from typing import Any

from executive.mission.types import Poi
from executive.schema import yaml_source


def vehicle_document(base: Path, name: str, description: str, tree: Path | None, autopilot: str,
                     url: str | None, sysid: int | None, parameters: dict[str, Any],
                     pois: Sequence[Poi]) -> dict[str, Any]:
    """The mission file at ``base`` as written, with this vehicle's name, tree (None: the mission's), autopilot,
    connection (None: the mission's) and system id, parameters and PoIs."""
    written = yaml_source.load(base).plain()
    document: dict[str, Any] = {key: value for key, value in written.items() if key not in ("pois", "parameters")}
    document["name"] = name
    document["description"] = description
    document["tree"] = str(tree or (base.parent / written["tree"]).resolve())
    if "leaves" in written:
        document["leaves"] = [_absolute(base, entry) for entry in written["leaves"]]
    document["autopilot"] = autopilot
    connection = dict(written.get("connection") or {})
    if url is not None:
        connection["url"] = url
        if not _serial(url):
            connection.pop("baud", None)
    if sysid is not None:
        connection["target_system"] = sysid
    if connection:
        document["connection"] = connection
    document["parameters"] = {key: _plain(value) for key, value in parameters.items()}
    document["pois"] = [_poi(poi) for poi in pois]
    return document


def _serial(url: str) -> bool:
    from executive.mavlink.link_config import LinkConfig
    return LinkConfig(url=url).is_serial


def _absolute(base: Path, entry: Any) -> Any:
    """A ``leaves:`` entry: a .py file made absolute, a module name as it is."""
    if isinstance(entry, str) and entry.endswith(".py"):
        return str((base.parent / entry).resolve())
    return entry


def _plain(value: Any) -> Any:
    if isinstance(value, tuple):
        return [_plain(v) for v in value]
    if isinstance(value, dict):
        return {k: _plain(v) for k, v in value.items()}
    return value


def _poi(poi: Poi) -> dict[str, Any]:
    out: dict[str, Any] = {"lat": poi.lat, "lon": poi.lon}
    for key in ("alt", "hold_s", "name", "photo"):
        value = getattr(poi, key)
        if value is not None:
            out[key] = value
    if poi.in_run:
        out["in_run"] = True
    return out
