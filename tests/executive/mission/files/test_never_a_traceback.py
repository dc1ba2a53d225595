"""Damaged files (bytes and JSON structure mutated at random, seeded) load or are refused: never a traceback."""

import copy
import json
import random

import pytest

from executive.mission.files import document_as_json, read_mission_file
from executive.mission.files.checks import Limits, check_document
from executive.schema.yaml_source import Problems
from tests.conftest import SHARED

REAL = SHARED / "fixtures" / "real-world"
OWN_CSV = b"# pois\nname,lat,lon,alt,hold_s,photo\ntower,-30.07,-51.11,35,2,true\n\"gate, west\",-30.08,-51.12,,,\n"
OWN_GEOJSON = json.dumps({"type": "FeatureCollection", "features": [
    {"type": "Feature", "properties": {"name": "mast", "alt": 30},
     "geometry": {"type": "Point", "coordinates": [-51.11, -30.07]}},
    {"type": "Feature", "properties": {"hold_s": 3},
     "geometry": {"type": "LineString", "coordinates": [[-51.14, -30.10], [-51.15, -30.11]]}}]}).encode()
OWN_KML = (b'<?xml version="1.0" encoding="UTF-8"?>\n<kml xmlns="http://www.opengis.net/kml/2.2"><Document>\n'
           b'<Placemark><name>mast</name><ExtendedData><Data name="alt"><value>30</value></Data></ExtendedData>\n'
           b'<Point><coordinates>-51.11,-30.07,0</coordinates></Point></Placemark>\n'
           b'<Placemark><LineString><altitudeMode>relativeToGround</altitudeMode><coordinates>\n'
           b'-51.14,-30.10,20 -51.15,-30.11,20\n</coordinates></LineString></Placemark></Document></kml>\n')
INSERTS = [b"null", b"\t", b"\n", b"\r\n", b"-", b"9999", b"nan", b"1e400", b"[", b"}", b'"', b",", b"\xff", b"\x00"]
VALUES = [None, 0, -1, 1e308, "x", [], {}, [1], [None, None], True, 5001, {"type": "SimpleItem"}, [[1, 2]]]


def _sources():
    own = [("own.csv", OWN_CSV), ("own.geojson", OWN_GEOJSON), ("own.kml", OWN_KML)]
    real = [(p.name, p.read_bytes()) for p in sorted(REAL.rglob("*")) if p.is_file() and p.suffix != ".md"] \
        if REAL.is_dir() else []
    return own + real


def _load(path):
    try:
        doc = read_mission_file(path)
    except Problems as exc:
        assert all(str(e.loc).startswith(str(path)) for e in exc.errors)
        assert "unexpected structure" not in str(exc), str(exc)  # every shape is foreseen by a reader check
        return
    for use in ("pois", "mission"):
        check_document(doc, use, Limits(40, 120, 800))
    json.dumps(document_as_json(doc))


def test_damaged_bytes(tmp_path):
    r = random.Random(1)
    sources = _sources()
    for i in range(600):
        name, data = r.choice(sources)
        data = bytearray(data)
        for _ in range(r.randint(1, 6)):
            pos = r.randrange(max(1, len(data)))
            op = r.random()
            if op < 0.3 and data:
                del data[pos:pos + r.randint(1, 20)]
            elif op < 0.6:
                data[pos:pos] = r.choice(INSERTS)
            elif data:
                data[pos] = r.randrange(256)
        f = tmp_path / f"{i}-{name}"
        f.write_bytes(bytes(data))
        _load(f)


def _paths(o, path=()):
    yield path
    if isinstance(o, dict):
        for k, v in o.items():
            yield from _paths(v, path + (k,))
    elif isinstance(o, list):
        for i, v in enumerate(o):
            yield from _paths(v, path + (i,))


@pytest.mark.parametrize("suffix", [".plan", ".mission", ".geojson"])
def test_damaged_json_structure(tmp_path, suffix):
    r = random.Random(suffix)
    sources = [json.loads(d) for n, d in _sources() if n.endswith(suffix)]
    if not sources:
        pytest.skip(f"no {suffix} file to start from ({REAL} absent)")
    for i in range(300):
        doc = copy.deepcopy(r.choice(sources))
        for _ in range(r.randint(1, 3)):
            paths = [p for p in _paths(doc) if p]
            if not paths:
                break
            p = r.choice(paths)
            parent = doc
            for k in p[:-1]:
                parent = parent[k]
            if isinstance(parent, dict) and r.random() < 0.2:
                del parent[p[-1]]
            else:
                parent[p[-1]] = copy.deepcopy(r.choice(VALUES))
        f = tmp_path / f"{i}{suffix}"
        f.write_text(json.dumps(doc, indent=1))
        _load(f)
