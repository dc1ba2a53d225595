"""Every PoI and mission parser on random bytes and on mutated real files: items or a clean error (issue 13)."""

from __future__ import annotations

import random
import struct
import tempfile
from pathlib import Path

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from executive.mission.files import FORMATS, read_mission_file
from executive.mission.files.checks import Limits, check_document
from executive.schema.yaml_source import Problems
from tests.conftest import ROOT

pytestmark = pytest.mark.timeout(300)
REAL = ROOT.parent / "shared" / "fixtures" / "real-world"
SEEDS = sorted(p for p in REAL.rglob("*") if p.is_file() and p.name != "PROVENANCE.md") if REAL.exists() else []
SEEDS += [ROOT / "missions" / "path.poi"]
SUFFIXES = [".poi", ".waypoints", ".txt", ".plan", ".csv", ".geojson", ".json", ".mission", ""]


def _read(path: Path, fmt: str) -> None:
    try:
        doc = read_mission_file(path, fmt)
    except Problems as exc:
        assert exc.errors and all(str(e).startswith(str(path)) for e in exc.errors), [str(e) for e in exc.errors]
        return
    # What passes the checks `check`, `upload` and the loader apply is usable: PoIs on Earth, no NaN.
    for use in ("pois", "mission"):
        errors, _ = check_document(doc, use, Limits())
        assert all(str(e).startswith(str(path)) for e in errors), [str(e) for e in errors]
        if not errors and use == "pois":
            for poi in doc.pois:
                assert -90 <= poi.lat <= 90 and -180 <= poi.lon <= 180, (path.read_bytes()[:200], poi)


@settings(max_examples=400, deadline=None)
@given(data=st.binary(max_size=600), suffix=st.sampled_from(SUFFIXES), fmt=st.sampled_from(["auto", *FORMATS]))
def test_random_bytes_are_items_or_a_clean_error(data, suffix, fmt):
    with tempfile.TemporaryDirectory() as tmp:
        path = Path(tmp) / f"input{suffix}"
        path.write_bytes(data)
        _read(path, fmt)


@settings(max_examples=400, deadline=None)
@given(text=st.text(alphabet=st.sampled_from(list("QGC WPL 110\t\n0123456789.-,{}[]\":latlonalt")), max_size=400),
       suffix=st.sampled_from(SUFFIXES))
def test_text_made_of_the_formats_own_pieces_is_items_or_a_clean_error(text, suffix):
    with tempfile.TemporaryDirectory() as tmp:
        path = Path(tmp) / f"input{suffix}"
        path.write_text(text)
        _read(path, "auto")


def _mutate(data: bytes, rng: random.Random) -> bytes:
    b = bytearray(data)
    for _ in range(rng.choice([1, 1, 1, 2, 4, 8])):
        i = rng.randrange(len(b) + 1)
        op = rng.randrange(8)
        digits = [k for k in range(len(b)) if 48 <= b[k] <= 57]
        if op >= 6 and digits:  # a number changed, the format kept: exercises what parses
            b[rng.choice(digits)] = rng.randrange(48, 58)
        elif op == 0 and b:
            del b[i % len(b): i % len(b) + rng.randint(1, 20)]
        elif op == 1:
            b[i:i] = rng.choice([b"\t", b"\n", b",", b"nan", b"inf", b"-1e400", b"\x00", b"\xff\xfe", b'"', b"}",
                                 struct.pack("<d", float("nan")), b"999.9"])
        elif op == 2 and b:
            b[i % len(b)] = rng.randrange(256)
        elif op == 3:
            del b[i:]
        elif op == 4 and b:
            j = rng.randrange(len(b))
            b[i:i] = b[j:j + rng.randint(1, 40)]
        else:
            b = bytearray(b.replace(b"\n", b"\r\n", 1))
    return bytes(b)


@pytest.mark.skipif(not REAL.exists(), reason=f"no real-world fixtures at {REAL}")
@settings(max_examples=500, deadline=None)
@given(seed=st.integers(0, 2**32 - 1), which=st.sampled_from(SEEDS))
def test_a_mutated_real_file_is_items_or_a_clean_error(seed, which):
    with tempfile.TemporaryDirectory() as tmp:
        path = Path(tmp) / which.name
        path.write_bytes(_mutate(which.read_bytes(), random.Random(seed)))
        _read(path, "auto")
