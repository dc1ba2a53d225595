"""A campaign's flights are drawn from its seed: flight N of seed S is the same flight however many there are."""

import pytest

from executive.campaign.schedule import DEFAULT_RATES, FaultClass, MissionLimits, draw, parse_rates

LIMITS = MissionLimits()


def test_the_same_seed_and_number_draw_the_same_flight_and_another_seed_another():
    a = [draw(5, n, DEFAULT_RATES, LIMITS) for n in range(1, 40)]
    assert a == [draw(5, n, DEFAULT_RATES, LIMITS) for n in range(1, 40)]
    assert a != [draw(6, n, DEFAULT_RATES, LIMITS) for n in range(1, 40)]
    assert len({s.seed for s in a}) == len(a)


def test_rates_choose_the_classes_and_every_class_is_drawn_with_its_faults():
    every = dict.fromkeys(FaultClass, 1.0)
    spec = draw(1, 1, every, LIMITS)
    assert set(spec.classes) == {c.value for c in FaultClass}
    kinds = {f.split(":")[0] for f in spec.faults}
    assert {"battery", "gps", "outage", "loss", "garbage", "mode", "push", "ack", "nack", "dup", "late",
            "disorder"} <= kinds
    assert any(p.startswith("BATT_FS_LOW_ACT=") for p in spec.params)
    wind = dict(p.split("=") for p in spec.params if p.startswith("SIM_WIND_"))
    assert 2 <= float(wind["SIM_WIND_SPD"]) <= 14 and 0 <= float(wind["SIM_WIND_DIR"]) <= 360
    # What each autopilot cannot take is not drawn for it: SITL's answers are its own, PX4's wind unmeasured.
    assert not {"push", "refusal", "odd_ack", "nack", "dup", "late", "disorder"} & set(
        draw(1, 1, every, LIMITS, autopilot="ardupilot-sitl").classes)
    assert "wind" not in draw(1, 1, every, LIMITS, autopilot="px4").classes
    assert draw(1, 1, {}, LIMITS).faults == ()
    assert all(set(draw(2, n, {FaultClass.GPS: 1.0}, LIMITS).classes) == {"gps"} for n in range(1, 10))


def test_a_random_world_puts_the_pois_within_the_fence_and_the_battery_between_its_thresholds():
    limits = MissionLimits(battery_low_pct=30, battery_critical_pct=12, max_distance_m=500)
    from executive.mission.geodesy import distance_m
    for n in range(1, 50):
        spec = draw(3, n, {FaultClass.BATTERY: 1.0}, limits)
        assert spec.home is not None and spec.pois and 3 <= len(spec.pois) <= 12
        assert all(distance_m(spec.home[0], spec.home[1], lat, lon) <= 0.7 * 500 + 1 for lat, lon in spec.pois)
        levels = [float(f.split(":")[1].split("@")[0]) for f in spec.faults]
        assert levels and all(0 < pct < 30 for pct in levels)
        assert "--sim-home=" + f"{spec.home[0]:.7f}".rstrip("0") in " ".join(spec.sim_args())


@pytest.mark.parametrize("spec, message", [
    ("warp", "unknown fault class 'warp'"), ("battery=2", "outside 0 to 1"), ("gps=x", "is no number"),
    ("", "expected all | none"),
])
def test_a_bad_faults_spec_names_the_expected_form(spec, message):
    with pytest.raises(ValueError, match=message):
        parse_rates(spec)


def test_faults_all_none_and_a_list():
    assert parse_rates("all") == DEFAULT_RATES and parse_rates("none") == {}
    assert parse_rates("battery=0.5, gps") == {FaultClass.BATTERY: 0.5, FaultClass.GPS: DEFAULT_RATES[FaultClass.GPS]}
