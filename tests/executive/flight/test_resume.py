"""What a flight log says was reached, for --resume: from its summary, or from its ticks when it has none."""

import json

import pytest

from executive.flight.resume import read_reached
from executive.schema.yaml_source import Problems


def _log(tmp_path, *records, tail=""):
    path = tmp_path / "f.jsonl"
    path.write_text("".join(json.dumps(r) + "\n" for r in records) + tail)
    return path


HEADER = {"t": 0.0, "tick": 0, "header": {"mission": "m", "pois_digest": "d", "pois_done_before": [],
                                          "poi_numbers": None}}


def test_the_summary_says_which_pois_were_done(tmp_path):
    got = read_reached(_log(tmp_path, HEADER, {"tick": 9, "summary": {"pois_done": [1, 2, 5]}}))
    assert (got.mission, got.pois_digest, got.done, got.ended) == ("m", "d", (1, 2, 5), True)


def test_a_flight_killed_before_its_summary_is_read_from_its_last_progress(tmp_path):
    # The route flew the PoIs as read in the order 3, 1, 2; the first two of it were reached: PoIs 3 and 1.
    got = read_reached(_log(tmp_path, HEADER,
                            {"tick": 3, "blackboard": {"route": {"order": [2, 0, 1]}}},
                            {"tick": 5, "blackboard": {"progress": {"pois_reached": 1, "reached": [1]}}},
                            {"tick": 7, "blackboard": {"progress": {"pois_reached": 2, "reached": [1, 2]}}},
                            tail='{"tick": 8, "teleme'))  # the last line cut short by the power
    assert got.done == (1, 3) and not got.ended


def test_a_resumed_flight_killed_counts_its_earlier_pois_and_its_own_numbering(tmp_path):
    header = {"t": 0.0, "tick": 0, "header": {"mission": "m", "pois_digest": "d", "pois_done_before": [1, 2],
                                              "poi_numbers": [3, 4, 5]}}
    got = read_reached(_log(tmp_path, header, {"tick": 3, "blackboard": {"route": {"order": [1, 0, 2]}}},
                            {"tick": 5, "blackboard": {"progress": {"reached": [1]}}}))
    assert got.done == (1, 2, 4)  # flown first: the second left, PoI 4 of the file


@pytest.mark.parametrize("text, where, words", [
    ("", ":1", "no header line"),
    ('{"tick": 1}\n', ":1", "no header line"),
    ('garbage\n{"header": {}}\n', ":1", "not a JSON line"),
])
def test_what_is_no_flight_log_is_refused_with_its_line(tmp_path, text, where, words):
    path = tmp_path / "f.jsonl"
    path.write_text(text)
    with pytest.raises(Problems) as exc:
        read_reached(path)
    assert f"{path}{where}" in str(exc.value) and words in str(exc.value), str(exc.value)
