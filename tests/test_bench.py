"""The benchmarks run (tiny sizes, once) so they do not rot; nothing here looks at a time."""

import json
import os
import subprocess
import sys

import pytest

from tests.conftest import ROOT

pytestmark = [pytest.mark.slow, pytest.mark.timeout(300)]


def test_python_m_bench_quick_runs_every_benchmark_it_can(tmp_path):
    results = tmp_path / "results"
    proc = subprocess.run([sys.executable, "-m", "bench", "--quick"], capture_output=True, text=True, cwd=ROOT,
                          timeout=280, env=dict(os.environ, BENCH_RESULTS=str(results), PYTHONUNBUFFERED="1"))
    records = {path.stem: json.loads(path.read_text())["records"] for path in results.glob("*.json")}
    assert all(len(r) == 1 and r[0]["quick"] for r in records.values()), records  # each run once, said quick
    data = {name: r[-1] for name, r in records.items()}
    assert {"upload", "startup", "parse", "survey", "reaction", "load", "links", "soak", "api",
            "campaign"} <= set(data), \
        f"exit {proc.returncode}\n{proc.stdout}\n{proc.stderr[-4000:]}"

    def figures(name):
        got = data[name]["figures"]
        assert got and not [f for f in got if f["error"]], got
        return got

    upload = figures("upload")
    assert {"bt-exec", "MAVSDK MissionRaw", "pymavlink loop"} <= {f["contender"] for f in upload}
    assert all(f["seconds"] for f in upload), upload
    assert all(f["extra"].get("request_to_item_us") for f in upload if "UDP" in f["case"]), upload  # the tap
    serial = [f for f in upload if "baud" in f["case"]]
    assert serial and all(f["extra"]["floor_s"] > 0 for f in serial), upload  # the slow line, against its floor
    # MAVSDK's own debug log goes to a file beside the records, not into the benchmark's output.
    assert "Discovered component" not in proc.stdout + proc.stderr
    assert "Discovered component" in (tmp_path / "upload-mavsdk.log").read_text()
    assert {"import floor", "bt-exec --help"} <= {f["contender"] for f in figures("startup")}
    assert all(f["seconds"] for f in figures("parse") + figures("survey"))
    assert all(f["extra"]["trials"] == 1 for f in figures("reaction")), data["reaction"]
    assert {"bt-exec", "bare pymavlink reader"} <= {f["contender"] for f in figures("load")}
    assert data["soak"]["figures"][0]["extra"]["completed"] == 2, data["soak"]
    viewers = [f for f in figures("api") if "viewers" in f["contender"]]
    assert viewers and viewers[0]["extra"]["viewer_bytes_per_s"] > 0 and viewers[0]["extra"]["tick_p99_ms"] > 0
    campaign = figures("campaign")
    assert {"local pool, 2 workers"} <= {f["contender"] for f in campaign}, campaign
    assert all(f["extra"]["flights_per_min"] > 0 and f["extra"]["violations"] == 0 for f in campaign), campaign
    fleet = figures("fleet")  # OR-Tools is in the test extra
    assert fleet[0]["extra"]["makespan_s"][0] < fleet[0]["extra"]["single_vehicle_s"][0], fleet
    links = data["links"]["figures"]
    assert links and all(f["extra"]["wrong"] == 0 for f in links), links  # never a wrong mission or silent failure
    try:
        import elkai  # noqa: F401
    except ImportError:  # the bench extra is not installed: said so, and the exit code shows it
        assert proc.returncode == 1 and "route" not in data, proc.stdout[-2000:]
        return
    assert proc.returncode == 0, proc.stderr[-2000:]
    route = figures("route")
    assert {"best", "LKH (elkai)"} <= {f["contender"] for f in route}, route


def test_an_unknown_benchmark_is_named():
    proc = subprocess.run([sys.executable, "-m", "bench", "warp"], capture_output=True, text=True, cwd=ROOT,
                          timeout=60)
    assert proc.returncode == 2 and "unknown benchmark warp" in proc.stderr
