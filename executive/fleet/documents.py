"""Each vehicle's own mission file: the base mission's as written, with its connection, parameters, layer, tree and
its share of the work inline, every path made absolute so that the file loads from wherever it is written."""

from __future__ import annotations

from pathlib import Path
from typing import TYPE_CHECKING, Any, Sequence

from executive.mission.types import Poi
from executive.schema import yaml_source

if TYPE_CHECKING:
    from executive.fleet.file import Fleet, FleetVehicle


def vehicle_document(fleet: "Fleet", vehicle: "FleetVehicle", pois: Sequence[Poi]) -> dict[str, Any]:
    base = fleet.mission.path
    written = yaml_source.load(base).plain()
    document: dict[str, Any] = {key: value for key, value in written.items() if key not in ("pois", "parameters")}
    document["name"] = f"{fleet.name}: {vehicle.name}"
    document["description"] = (f"{vehicle.name}'s part of fleet {fleet.path.name} ({len(pois)} PoIs), from the "
                               f"mission {base.name}")
    document["tree"] = str(vehicle.tree or (base.parent / written["tree"]).resolve())
    if "leaves" in written:
        document["leaves"] = [_absolute(base, entry) for entry in written["leaves"]]
    document["autopilot"] = vehicle.autopilot.value
    connection = dict(written.get("connection") or {})
    if vehicle.connection is not None:
        connection["url"] = vehicle.connection
        connection.pop("baud", None) if not _serial(vehicle.connection) else None
    if vehicle.sysid is not None:
        connection["target_system"] = vehicle.sysid
    if connection:
        document["connection"] = connection
    document["parameters"] = {key: _plain(value) for key, value in vehicle.given.items()}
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
    return out
