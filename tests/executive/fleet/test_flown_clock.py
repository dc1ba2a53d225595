"""The flown makespan on the vehicles' own clocks (their autopilots' seconds since boot, the API's
autopilot_time_s), not the wall's: SITL at a speed-up (or slower, under load) flies seconds of its own."""

from types import SimpleNamespace

import pytest

from executive.fleet.separation import SeparationWatch
from executive.fleet.summary import fleet_summary
from executive.fleet.vehicles import VehicleTrack


def flown(track: VehicleTrack, boot_s: float, rate: float, armed_from: float, armed_to: float, until: float) -> None:
    """Polled 4 times a wall second from wall 1000: its autopilot ``rate`` times faster than the wall."""
    for k in range(int(until * 4) + 1):
        t = k / 4
        track.clock_sample({"autopilot_time_s": boot_s + rate * t, "armed": armed_from <= t < armed_to}, 1000 + t)


def coordinator(tracks: list[VehicleTrack], released: float, ended: float, speedup: float = 1.0) -> SimpleNamespace:
    return SimpleNamespace(pois=[], tracks=tracks, uncovered={}, released_at=released, ended_at=ended,
                           speedup=speedup, earlier=[], reallocations=[], plan={"makespan_s": 700.0},
                           fleet=SimpleNamespace(name="f"), folder="run",
                           watch=SeparationWatch(15.0, 5.0))


def test_sitl_at_a_speed_up_the_flown_makespan_is_in_its_own_seconds():
    # Two SITLs at speed-up about 10 (one slower under load: 7.5), the coordinator itself at speed-up 1 (a real
    # link: bt-exec fleet without --sim knows no speed-up). Released at wall 1002, landed at 1080 and 1090.
    alpha, bravo = VehicleTrack("alpha", 0, None), VehicleTrack("bravo", 1, None)
    flown(alpha, 50.0, 10.0, 5.0, 80.0, 100.0)
    flown(bravo, 20.0, 7.5, 6.0, 90.0, 100.0)
    s = fleet_summary(coordinator([alpha, bravo], 1002.0, 1100.0))
    assert [v["flown_s"] for v in s["vehicles"]] == [780.0, 7.5 * 88]
    assert s["makespan"]["flown_s"] == 780.0 and s["makespan"]["flown_clock"] == "autopilot"


def test_the_clock_survives_an_attach_and_without_one_it_is_the_wall_times_the_speed_up():
    alpha = VehicleTrack("alpha", 0, None)
    flown(alpha, 50.0, 10.0, 5.0, 80.0, 100.0)
    again = VehicleTrack("alpha", 0, None)
    again.restore(alpha.as_record())
    assert again.flown_s(1002.0, 1100.0) == 780.0
    silent = VehicleTrack("bravo", 1, None)  # an API that never said its autopilot's time
    s = fleet_summary(coordinator([silent], 1002.0, 1100.0, speedup=10.0))
    assert s["makespan"]["flown_s"] == 980.0 and s["makespan"]["flown_clock"] == "wall"


def test_a_clock_first_heard_just_after_the_release_is_reckoned_back_to_it():
    # The release follows each executive's first answer, which may not yet tell its autopilot's time: seen in a
    # rehearsal, every vehicle's first sample came 75 ms after the release, and the makespan fell back to the wall.
    alpha = VehicleTrack("alpha", 0, None)
    flown(alpha, 50.0, 10.0, 5.0, 80.0, 100.0)  # its first sample at wall 1000
    assert alpha.flown_s(999.9) == pytest.approx(850.0 - 49.0)  # landed at 850 s; at 999.9 its clock read 49 s
    s = fleet_summary(coordinator([alpha], 999.9, 1100.0))
    assert s["makespan"]["flown_clock"] == "autopilot"
    assert alpha.flown_s(997.0) is None  # further back than the first poll can be: its clock does not cover it


def test_a_restarted_autopilot_starts_its_clock_again():
    alpha = VehicleTrack("alpha", 0, None)
    flown(alpha, 500.0, 1.0, 0.0, 50.0, 40.0)
    alpha.clock_sample({"autopilot_time_s": 3.0, "armed": False}, 1041.0)  # time_boot_ms went back
    assert alpha.flown_s(1002.0) is None  # its clock no longer covers the release


def test_the_clock_saved_is_its_samples_to_the_millisecond_through_thinning_and_a_restart():
    # Saved every second, the record rounds each pair once: it must stay the whole clock, rounded.
    from executive.fleet.vehicles import CLOCK_SAMPLES

    track = VehicleTrack("alpha", 0, None)
    saved = []
    restart = CLOCK_SAMPLES + 100
    for k in range(CLOCK_SAMPLES + 150):
        boot = 0.0 if k < restart else -500.0  # its autopilot restarted: its clock goes back
        track.clock_sample({"autopilot_time_s": boot + 1000.0 + k * 0.2503 + 1e-4, "armed": True},
                           1000.0 + k * 0.25031)
        if k % 3 == 0 or k == CLOCK_SAMPLES + 1:
            saved.append((track.as_record()["clock"], [[round(w, 3), round(a, 3)] for w, a in track.clock]))
    assert all(record == expected for record, expected in saved)
    assert len(saved[-1][0]) < CLOCK_SAMPLES // 2  # (the restart was seen)
    record = track.as_record()["clock"]
    record.append([0.0, 0.0])  # a record's list is its own
    assert track.as_record()["clock"] != record
