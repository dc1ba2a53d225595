"""Points of interest: where they come from and how they are read.

Formats so far:

* ``path.poi`` binary: consecutive little-endian (latitude, longitude) pairs
  of float64 (default) or float32, nothing else in the file;
* an inline YAML list in the mission file: ``[lat, lon]`` pairs or
  ``{lat: …, lon: …, photo: true}`` maps.
"""

from __future__ import annotations

import math
import struct
from dataclasses import dataclass
from pathlib import Path

from executive.yaml_source import Located, Problems, SchemaError

POI_FORMATS = {"float64": "<dd", "float32": "<ff"}


@dataclass(frozen=True)
class Poi:
    lat: float
    lon: float
    photo: bool | None = None  # None: the mission's default


@dataclass(frozen=True)
class PoiSource:
    """Where a mission's PoIs come from: a file or an inline list."""

    path: Path | None = None
    format: str = "float64"
    inline: tuple[Poi, ...] | None = None

    def read(self) -> list[Poi]:
        if self.inline is not None:
            return list(self.inline)
        if self.path is None:
            raise ValueError("a PoI source needs a path or an inline list")
        return read_poi_file(self.path, self.format)

    def describe(self) -> str:
        if self.inline is not None:
            return f"{len(self.inline)} inline PoIs"
        return f"{self.path} ({self.format})"


def _check_coordinate(lat: float, lon: float) -> str | None:
    if not (math.isfinite(lat) and math.isfinite(lon)):
        return f"coordinate ({lat}, {lon}) is not a finite number"
    if not -90.0 <= lat <= 90.0:
        return f"latitude {lat} is outside -90..90"
    if not -180.0 <= lon <= 180.0:
        return f"longitude {lon} is outside -180..180"
    return None


def read_poi_file(path: Path, fmt: str = "float64") -> list[Poi]:
    """Read a binary PoI file; raises :class:`Problems` naming the byte offset."""
    layout = POI_FORMATS[fmt]
    size = struct.calcsize(layout)
    try:
        data = Path(path).read_bytes()
    except OSError as exc:
        raise Problems([SchemaError(f"{path}", f"cannot read PoI file: {exc.strerror or exc}")])
    if not data:
        raise Problems([SchemaError(f"{path}", "PoI file is empty; expected (lat, lon) pairs")])
    if len(data) % size:
        whole = len(data) - len(data) % size
        raise Problems([SchemaError(
            f"{path}: byte {whole}",
            f"{len(data)} bytes is not a whole number of {fmt} (lat, lon) pairs of {size} bytes; "
            f"{len(data) % size} bytes left over at byte offset {whole}")])
    pois = []
    errors = []
    for i, (lat, lon) in enumerate(struct.iter_unpack(layout, data)):
        problem = _check_coordinate(lat, lon)
        if problem:
            errors.append(SchemaError(f"{path}: byte {i * size}", f"PoI {i}: {problem}"))
        pois.append(Poi(lat, lon))
    if errors:
        raise Problems(errors)
    return pois


def write_poi_file(path: Path, pois: list[tuple[float, float]], fmt: str = "float64") -> None:
    layout = POI_FORMATS[fmt]
    Path(path).write_bytes(b"".join(struct.pack(layout, lat, lon) for lat, lon in pois))


def parse_inline(node: Located) -> tuple[list[Poi], list[SchemaError]]:
    """PoIs from a YAML list of ``[lat, lon]`` or ``{lat, lon, photo}``."""
    pois, errors = [], []
    expected = "expected [lat, lon] or {lat: …, lon: …, photo: true|false}"
    for i, entry in enumerate(node.value):
        photo = None
        if entry.is_list and len(entry.value) == 2:
            lat, lon = (v.value for v in entry.value)
        elif entry.is_map:
            unknown = set(entry.value) - {"lat", "lon", "photo"}
            if unknown or "lat" not in entry.value or "lon" not in entry.value:
                errors.append(SchemaError(entry.loc, f"PoI {i}: {expected}"))
                continue
            lat, lon = entry.value["lat"].value, entry.value["lon"].value
            if "photo" in entry.value:
                photo = entry.value["photo"].value
                if not isinstance(photo, bool):
                    errors.append(SchemaError(entry.value["photo"].loc, f"PoI {i}: photo must be true or false"))
                    continue
        else:
            errors.append(SchemaError(entry.loc, f"PoI {i}: {expected}"))
            continue
        if not all(isinstance(v, (int, float)) and not isinstance(v, bool) for v in (lat, lon)):
            errors.append(SchemaError(entry.loc, f"PoI {i}: lat and lon must be numbers in degrees"))
            continue
        problem = _check_coordinate(float(lat), float(lon))
        if problem:
            errors.append(SchemaError(entry.loc, f"PoI {i}: {problem}"))
            continue
        pois.append(Poi(float(lat), float(lon), photo))
    if not pois and not errors:
        errors.append(SchemaError(node.loc, "the PoI list is empty"))
    return pois, errors
