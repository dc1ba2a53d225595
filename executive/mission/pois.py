"""Points of interest, where a mission's come from, and the inline YAML list.

The file formats are read by :mod:`executive.mission.files`; an inline list in
the mission file holds ``[lat, lon]`` pairs or ``{lat, lon, alt, hold_s, name,
photo}`` maps.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING

from executive.mission.files.document import FileFormat
from executive.mission.types import Poi, PoiUse, check_poi_position
from executive.schema.counts import counted
from executive.schema.yaml_source import Located, Problems, SchemaError

if TYPE_CHECKING:
    from executive.mission.files import MissionDocument
    from executive.mission.survey import Survey

@dataclass(frozen=True)
class PoiSource:
    """Where a mission's PoIs come from: a file (any format of :mod:`executive.mission.files`) or an inline list.

    ``use`` says what a mission file (QGC WPL, ``.plan``) is for: ``pois`` takes
    its waypoints' positions as PoIs (the executive builds take-off, route and
    end), ``mission`` uploads the file's own items as they are.
    """

    path: Path | None = None
    format: str = FileFormat.AUTO  # a registered format's name (executive.mission.files.registry)
    inline: tuple[Poi, ...] | None = None
    use: PoiUse = PoiUse.POIS
    survey: Survey | None = None  # a grid over a polygon (executive.mission.survey)

    def load(self) -> MissionDocument:
        """The file read (raises :class:`Problems` naming the file and line)."""
        from executive.mission.files import MissionDocument, read_mission_file
        if self.inline is not None:
            return MissionDocument(None, FileFormat.INLINE, self.inline)
        if self.survey is not None:
            try:
                pois, warnings = self.survey.grid()
            except ValueError as exc:
                raise Problems([SchemaError(self.survey.area.where, str(exc))]) from None
            return MissionDocument(self.path, FileFormat.SURVEY, tuple(pois),
                                   notes=(self.survey.describe(pois), *warnings), ordered=True)
        if self.path is None:
            raise ValueError("a PoI source needs a path or an inline list")
        return read_mission_file(self.path, self.format)

    def read(self) -> list[Poi]:
        return list(self.load().pois)

    def describe(self) -> str:
        if self.survey is not None:
            return f"survey grid over {self.survey.area.where}"
        if self.inline is not None:
            return f"{counted(len(self.inline), 'inline PoI')}"
        return f"{self.path} ({self.format}, use {self.use})" if self.use != PoiUse.POIS else f"{self.path}"


INLINE_FIELDS = {"lat": "degrees", "lon": "degrees", "alt": "metres above home", "hold_s": "seconds",
                 "name": "text", "photo": "true|false", "in_run": "true|false"}


def parse_inline(node: Located) -> tuple[list[Poi], list[SchemaError]]:
    """PoIs from a YAML list of ``[lat, lon]`` or ``{lat, lon, alt, hold_s, name, photo, in_run}`` (1-based in
    messages). ``in_run``: the leg to it continues a survey's run (a fleet's share of a grid), never lifted to a
    transit layer (BuildMission's ``transit_layer``)."""
    pois, errors = [], []
    expected = "expected [lat, lon] or {" + ", ".join(f"{k}: {v}" for k, v in INLINE_FIELDS.items()) + "}"
    for number, entry in enumerate(node.value, start=1):
        values: dict[str, object] = {}
        if entry.is_list and len(entry.value) == 2:
            values = {"lat": entry.value[0].value, "lon": entry.value[1].value}
        elif entry.is_map and "lat" in entry.value and "lon" in entry.value and set(entry.value) <= set(INLINE_FIELDS):
            values = {k: v.value for k, v in entry.value.items()}
        else:
            errors.append(SchemaError(entry.loc, f"PoI {number}: {expected}"))
            continue
        problem = _inline_types(values)
        lat, lon = values["lat"], values["lon"]
        if problem is None:
            assert isinstance(lat, (int, float)) and isinstance(lon, (int, float))
            problem = check_poi_position(float(lat), float(lon))
        if problem:
            errors.append(SchemaError(entry.loc, f"PoI {number}: {problem}"))
            continue
        assert isinstance(lat, (int, float)) and isinstance(lon, (int, float))
        alt, hold, name, photo = (values.get(k) for k in ("alt", "hold_s", "name", "photo"))
        pois.append(Poi(float(lat), float(lon), photo if isinstance(photo, bool) else None,
                        float(alt) if isinstance(alt, (int, float)) else None,
                        float(hold) if isinstance(hold, (int, float)) else None,
                        name if isinstance(name, str) else None, where=str(entry.loc),
                        in_run=values.get("in_run") is True))
    if not pois and not errors:
        errors.append(SchemaError(node.loc, "the PoI list is empty"))
    return pois, errors


def _inline_types(values: dict[str, object]) -> str | None:
    def number(v: object) -> bool:
        return isinstance(v, (int, float)) and not isinstance(v, bool) and math.isfinite(v)
    if not (number(values["lat"]) and number(values["lon"])):
        return "lat and lon must be numbers in degrees"
    for key in ("alt", "hold_s"):
        if key in values and not number(values[key]):
            return f"{key} must be a number ({INLINE_FIELDS[key]})"
    if "hold_s" in values and float(values["hold_s"]) < 0:  # type: ignore[arg-type]
        return "hold_s must not be negative"
    if "name" in values and not isinstance(values["name"], str):
        return "name must be text"
    for key in ("photo", "in_run"):
        if key in values and not isinstance(values[key], bool):
            return f"{key} must be true or false"
    return None
