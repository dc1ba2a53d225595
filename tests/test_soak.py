"""Soak (issue 13): 10 survey flights back to back in one process; none fails, nothing grows (bench soak flies 30)."""

import pytest

from bench.soak import growth, soak

pytestmark = [pytest.mark.slow, pytest.mark.timeout(900)]


def test_ten_surveys_in_one_process_all_complete_and_leave_nothing_behind(tmp_path):
    records = soak(10, logs=tmp_path)
    failed = [r for r in records if r["code"] != 0]
    assert not failed, (failed, sorted(p.name for p in tmp_path.iterdir()))
    assert all(r["pois"] == "10/10" for r in records)
    grew = growth(records)
    assert grew["threads"] == 0 and grew["fds"] == 0, (grew, records)
    # Python objects: nothing kept from flight to flight (a kept tree, link or log is hundreds of kB).
    assert grew["heap_kb"] < 100, (grew, [r["heap_kb"] for r in records[1:]])
    # RSS moves with the allocator too (measured: +1.3 MB over 28 flights, slowing); a leak of a flight's worth
    # each time would be far more.
    assert grew["rss_mb"] < 4, (grew, [r["rss_mb"] for r in records])
