"""The coordinator's run folder record (coordinator.json), encoded a piece at a time: the very text json.dumps makes
of the whole, as its clock grows, is thinned and starts again."""

import json

from executive.fleet.vehicles import CLOCK_SAMPLES, VehicleTrack


def test_a_tracks_record_is_json_dumps_of_it_through_thinning_and_a_restart():
    track = VehicleTrack("alpha", 0, None, numbers=[3, -1], assigned=[3], reason="its \"mission\" é")
    restart = CLOCK_SAMPLES + 100
    checked = 0
    for k in range(CLOCK_SAMPLES + 150):
        boot = 0.0 if k < restart else -500.0  # its autopilot restarted: its clock goes back
        track.clock_sample({"autopilot_time_s": boot + 1000.0 + k * 0.2503 + 1e-4, "armed": k < 520},
                           1000.0 + k * 0.25031)
        if k % 7 == 0 or k in (CLOCK_SAMPLES, CLOCK_SAMPLES + 1, restart):
            assert track.record_json() == json.dumps(track.as_record(), default=str)
            checked += 1
    assert checked > 60
    assert track.landed_clock is not None


def test_an_empty_clock_is_an_empty_list():
    track = VehicleTrack("bravo", 1, None)
    assert track.record_json() == json.dumps(track.as_record(), default=str)
    assert json.loads(track.record_json())["clock"] == []
