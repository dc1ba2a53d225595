"""docs/performance.md is what ``python -m bench page`` writes from the benchmarks' committed records: nobody edits
it by hand, and every run a benchmark saves reaches it."""

from __future__ import annotations

import json
import shutil
import subprocess
import sys

from bench import common, page
from tests.conftest import ROOT


def test_the_committed_page_is_what_the_committed_records_make():
    assert (ROOT / "docs" / "performance.md").read_text() == page.page(ROOT / "bench" / "results"), \
        "docs/performance.md is not what bench/results/ and bench/page_frame.md make: run python -m bench page"


def test_every_record_is_dated_and_says_where_it_came_from():
    for path in sorted((ROOT / "bench" / "results").glob("*.json")):
        data = json.loads(path.read_text())
        assert data["benchmark"] == path.stem and data["records"], path
        for record in data["records"]:
            assert record["machine"], path
            if record.get("carried_over") or record.get("by_hand"):  # its date as given, if it was
                assert record["tables"] and not record["figures"], path
            else:  # a run the benchmark saved itself
                assert record["when"] and "load" in record and "commit" in record and record["figures"], path


def test_a_saved_run_appends_a_record_and_reaches_the_page(tmp_path, monkeypatch):
    records = tmp_path / "results"
    shutil.copytree(ROOT / "bench" / "results", records)
    monkeypatch.setattr(common, "RESULTS", records)
    before = len(common.load_records(records / "parse.json"))
    figure = common.Figure("parse", "reader path", "bt-exec", seconds=[0.5, 0.25, 0.75],
                           extra={"messages_per_s": 12345.0})
    common.save("parse", [figure], ["a note from the run"])
    saved = common.load_records(records / "parse.json")
    assert len(saved) == before + 1
    run = saved[-1]
    assert run["machine"] == common.machine() and len(run["load"]) == 3 and run["quick"] is False
    assert run["figures"][0]["median"] == 0.5 and run["notes"] == ["a note from the run"]
    text = page.page(records)
    assert "| reader path | bt-exec | 500 ms | 250 ms | 750 ms | 3 | messages_per_s 1.234e+04 |" in text
    assert f"`python -m bench parse` (the link's reader path, messages per second) on {run['when']}" in text
    assert f"commit {run['commit']}, {run['machine']}, load " in text
    assert "- a note from the run" in text
    assert text != page.page(ROOT / "bench" / "results")


def test_every_frame_marker_is_filled_and_every_carried_row_is_on_the_page():
    text = page.page(ROOT / "bench" / "results")
    assert "{{" not in text
    for path in sorted((ROOT / "bench" / "results").glob("*.json")):
        for record in json.loads(path.read_text())["records"]:
            for table in record.get("tables", []):
                for row in table["rows"]:
                    assert " | ".join(c.replace("|", "\\|") for c in row) in text, (path, row)


def test_the_anchors_other_pages_link_to_are_kept():
    text = (ROOT / "docs" / "performance.md").read_text()
    for heading in ("## Running the benchmarks", "## Fault campaigns", "## On the real autopilots"):
        assert f"\n{heading}\n" in text


def test_bench_page_check_says_a_stale_page(tmp_path):
    stale = tmp_path / "performance.md"
    stale.write_text("# Performance\n\nedited by hand\n")
    run = [sys.executable, "-m", "bench", "page", "--out", str(stale)]
    proc = subprocess.run([*run, "--check"], capture_output=True, text=True, cwd=ROOT, timeout=60)
    assert proc.returncode == 1 and "is not what the records make: run python -m bench page" in proc.stderr
    assert subprocess.run(run, capture_output=True, text=True, cwd=ROOT, timeout=60).returncode == 0
    assert stale.read_text() == (ROOT / "docs" / "performance.md").read_text()
    proc = subprocess.run([*run, "--check"], capture_output=True, text=True, cwd=ROOT, timeout=60)
    assert proc.returncode == 0, proc.stderr


def test_a_record_written_by_hand_is_a_row_marked_so_and_no_run(tmp_path):
    records = tmp_path / "results"
    shutil.copytree(ROOT / "bench" / "results", records)
    path = records / "startup.json"
    data = json.loads(path.read_text())
    data["records"].append({"when": "2026-12-25", "machine": "a Raspberry Pi 4", "by_hand": "callgrind, by hand",
                            "tables": [{"table": "benchmarks", "rows": [["check on a Pi", "1 s", "", "", ""]]}],
                            "figures": [], "notes": []})
    path.write_text(json.dumps(data))
    text = page.page(records)
    assert "| check on a Pi | 1 s |  |  |  | 2026-12-25, by hand |" in text
    assert text.split("### startup", 1)[1].split("###", 1)[0] == \
        page.page(ROOT / "bench" / "results").split("### startup", 1)[1].split("###", 1)[0]
