"""The binary ``.poi`` file: little-endian (latitude, longitude) pairs of float64 or float32, nothing else."""

from __future__ import annotations

import struct
from pathlib import Path

from executive.mission.files.document import FileFormat, MissionDocument
from executive.mission.files.format import Format
from executive.mission.types import Poi, check_poi_position
from executive.schema.yaml_source import SchemaError

LAYOUTS = {FileFormat.FLOAT64: "<dd", FileFormat.FLOAT32: "<ff"}
RESOLUTION_DEG = 1e-7  # MAVLink's MISSION_ITEM_INT carries degrees * 1e7


def read(path: Path, data: bytes, fmt: FileFormat) -> MissionDocument:
    """Raises :class:`SchemaError` (at a byte offset) for a file that is not whole, plausible pairs."""
    layout = LAYOUTS[fmt]
    size = struct.calcsize(layout)
    if len(data) % size:
        whole = len(data) - len(data) % size
        raise SchemaError(f"{path}: byte {whole}",
                          f"{len(data)} bytes is not a whole number of {fmt} (lat, lon) pairs of {size} bytes "
                          f"({len(data) % size} bytes left over)")
    pois = []
    for i, (lat, lon) in enumerate(struct.iter_unpack(layout, data)):
        problem = check_poi_position(lat, lon) or _implausible(lat, lon)
        where = f"{path}: byte {i * size}"
        if problem:
            raise SchemaError(where, f"PoI {i + 1} read as {fmt}: {problem}")
        pois.append(Poi(lat, lon, where=where))
    return MissionDocument(path, fmt, tuple(pois))


def _implausible(lat: float, lon: float) -> str | None:
    for name, v in (("latitude", lat), ("longitude", lon)):
        if v != 0.0 and abs(v) < RESOLUTION_DEG:
            return (f"{name} {v:.3g} is finer than MAVLink's 1e-7 degree resolution: not a coordinate "
                    f"(bytes of another format?)")
    return None


def write(path: Path, pois: list[tuple[float, float]], fmt: FileFormat = FileFormat.FLOAT64) -> None:
    layout = LAYOUTS[fmt]
    Path(path).write_bytes(b"".join(struct.pack(layout, lat, lon) for lat, lon in pois))


FLOAT64 = Format(FileFormat.FLOAT64, "binary .poi: little-endian float64 (lat, lon) pairs",
                 lambda c: read(c.path, c.data, FileFormat.FLOAT64), suffixes=(".poi",), text=False, binary=True)
FLOAT32 = Format(FileFormat.FLOAT32, "binary .poi: little-endian float32 (lat, lon) pairs",
                 lambda c: read(c.path, c.data, FileFormat.FLOAT32), text=False, binary=True)
