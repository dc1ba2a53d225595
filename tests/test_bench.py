"""The benchmarks run (tiny sizes, once) so they do not rot; nothing here looks at a time."""

import json
import os
import subprocess
import sys

import pytest

from tests.conftest import ROOT

pytestmark = [pytest.mark.slow, pytest.mark.timeout(300)]


def test_python_m_bench_quick_runs_every_benchmark_it_can(tmp_path):
    results = tmp_path / "results.json"
    proc = subprocess.run([sys.executable, "-m", "bench", "--quick"], capture_output=True, text=True, cwd=ROOT,
                          timeout=280, env=dict(os.environ, BENCH_RESULTS=str(results)))
    out = proc.stdout
    assert "Mission upload" in out and "bt-exec" in out and "MAVSDK MissionRaw" in out and "pymavlink loop" in out
    assert "Start-up" in out and "import floor" in out and "Reader path" in out and "The survey at speed-up" in out
    assert "pty at 57600 baud" in out and "× floor" in out and "µs" in out  # the slow line, the wire tap
    assert "Critical battery → LAND" in out and "In flight at ~450 messages/s" in out
    data = json.loads(results.read_text())
    assert {"upload", "startup", "parse", "survey", "reaction", "load", "links", "soak"} <= set(data)
    assert not [f for f in data["upload"]["figures"] if f["error"]], data["upload"]["figures"]
    assert all(f["extra"].get("request_to_item_us") for f in data["upload"]["figures"] if "UDP" in f["case"])
    assert all(f["extra"]["trials"] == 3 for f in data["reaction"]["figures"]), data["reaction"]
    assert not [f for f in data["load"]["figures"] if f["error"]], data["load"]["figures"]
    assert "Lossy and broken links" in out and "Soak" in out
    assert data["soak"]["figures"][0]["extra"]["completed"] == 2, data["soak"]
    links = data["links"]["figures"]
    assert links and all(f["extra"]["wrong"] == 0 for f in links), links  # never a wrong mission or silent failure
    try:
        import elkai  # noqa: F401
        assert proc.returncode == 0 and "best vs LKH" in out, proc.stderr[-2000:]
    except ImportError:  # the bench extra is not installed: said so, and the exit code shows it
        assert proc.returncode == 1 and "route: skipped, elkai not importable" in out


def test_an_unknown_benchmark_is_named():
    proc = subprocess.run([sys.executable, "-m", "bench", "warp"], capture_output=True, text=True, cwd=ROOT,
                          timeout=60)
    assert proc.returncode == 2 and "unknown benchmark warp" in proc.stderr
