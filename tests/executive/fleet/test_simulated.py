"""`bt-exec fleet --sim N`'s per-vehicle simulators (executive/fleet/simulated.py): system ids 1..N, homes a few
metres apart where the mission's fence allows a take-off, personalities, and each fault given to its vehicle only."""

from __future__ import annotations

import itertools

import pytest

from executive.cli.main import _parser  # the command line as `bt-exec run` parses it
from executive.fleet.simulated import simulated_homes, simulated_runs
from executive.mission.fence import FenceShape, Geofence
from executive.mission.geodesy import distance_m
from executive.mission.limits import takeoff_problem

HOME = (-30.0720, -51.1200, 70.0)


def option(args: list[str], name: str) -> list[str]:
    """Every value of ``name`` in ``args`` (as ``--name V`` or ``--name=V``)."""
    out = [b for a, b in itertools.pairwise(args) if a == name]
    return out + [a.split("=", 1)[1] for a in args if a.startswith(name + "=")]


def home_of(args: list[str]) -> tuple[float, float, float]:
    lat, lon, alt = (float(v) for v in option(args, "--sim-home")[0].split(","))
    return lat, lon, alt


def test_each_vehicle_is_its_own_system_on_its_own_simulator():
    runs = simulated_runs(3, [], HOME, ["ardupilot"], 10)
    assert len(runs) == 3
    assert [option(r, "--sim-sysid") for r in runs] == [["1"], ["2"], ["3"]]
    assert all(r[0] == "--sim" and option(r, "--speedup") == ["10"] for r in runs)
    assert all(option(r, "--sim-autopilot") == ["ardupilot"] and not option(r, "--sim-fault") for r in runs)


@pytest.mark.parametrize("n", [1, 2, 3, 5, 10])
def test_homes_a_few_metres_apart_around_the_missions_home(n):
    homes = [home_of(r) for r in simulated_runs(n, [], HOME, [], 1)]
    assert all(alt == HOME[2] for _, _, alt in homes)
    apart = [distance_m(a[0], a[1], b[0], b[1]) for a, b in itertools.combinations(homes, 2)]
    assert not apart or min(apart) >= 5
    nearest = [min(distance_m(a[0], a[1], b[0], b[1]) for b in homes if b is not a) for a in homes] if n > 1 else []
    assert all(5 <= d <= 10 for d in nearest)
    assert all(distance_m(HOME[0], HOME[1], lat, lon) <= 8 * n / 2 + 0.1 for lat, lon, _ in homes)


def test_mixed_personalities_one_per_vehicle():
    runs = simulated_runs(3, [], HOME, ["ardupilot", "px4", "any"], 10)
    assert [option(r, "--sim-autopilot") for r in runs] == [["ardupilot"], ["px4"], ["ardupilot"]]
    assert [option(r, "--sim-autopilot") for r in simulated_runs(2, [], HOME, ["px4"], 10)] == [["px4"], ["px4"]]


@pytest.mark.parametrize("autopilots, words", [(["ardupilot", "px4"], "2 autopilots for 3"),
                                               (["inav"], "'inav'")])
def test_personalities_that_do_not_fit_are_refused(autopilots, words):
    with pytest.raises(ValueError, match=words):
        simulated_runs(3, [], HOME, autopilots, 10)


def test_a_fault_goes_to_the_vehicle_it_names_only():
    runs = simulated_runs(3, ["2:battery:20@60", "3:gps:lost@30", "2:loss:0.1"], HOME, [], 10)
    assert [option(r, "--sim-fault") for r in runs] == [[], ["battery:20@60", "loss:0.1"], ["gps:lost@30"]]


def test_a_drop_out_as_a_user_says_it_takes_its_value_from_that_vehicles_thresholds():
    """The issue's own example, 2:battery_low@60: below that vehicle's battery_low_pct, above its critical."""
    thresholds = [{"battery_low_pct": 25.0, "battery_critical_pct": 10.0},
                  {"battery_low_pct": 40.0, "battery_critical_pct": 20.0}, {}]
    runs = simulated_runs(3, ["2:battery_low@60", "alpha:battery_critical@90", "charlie:gps_lost@30",
                              "bravo:loss:0.1"], HOME, [], 10, names=["alpha", "bravo", "charlie"],
                          thresholds=thresholds)
    assert [option(r, "--sim-fault") for r in runs] == [["battery:5@90"], ["battery:30@60", "loss:0.1"],
                                                        ["gps:lost@30"]]
    with pytest.raises(ValueError, match=r"no battery_low_pct.*K:battery:PCT@T"):
        simulated_runs(3, ["3:battery_low@60"], HOME, [], 10, thresholds=thresholds)


def test_a_bad_drop_out_on_the_command_line_is_exit_2_before_anything_starts(tmp_path, capsys):
    from executive.cli.main import main
    from tests.conftest import ROOT
    code = main(["fleet", str(ROOT / "missions" / "fleet.yaml"), "--sim", "--sim-fault", "2:battery_lo@60",
                 "--out", str(tmp_path / "run")])
    assert code == 2
    err = capsys.readouterr().err
    assert "--sim-fault '2:battery_lo@60'" in err and "battery_low | battery_critical | gps_lost" in err
    assert not (tmp_path / "run" / "executives.json").exists()


@pytest.mark.parametrize("fault, words", [
    ("4:battery:20@60", "vehicle 4 is not in the fleet \\(vehicles 1 to 3\\)"),
    ("0:battery:20@60", "vehicle 0 is not in the fleet"),
    ("battery:20@60", "expected K:KIND:VALUE\\[@T\\] or K:EVENT\\[@T\\], K the vehicle \\(1 to 3, or its name\\)"),
    ("alpha:battery:20", "expected K:KIND:VALUE"),
    ("battery_low@60", "which vehicle\\? expected K:KIND"),
    ("2:battery-low@60", "did you mean battery_low\\?"),
    ("2:Battery_Low@60", "did you mean battery_low\\?"),
    ("2:batery_low@60", "KIND one of.*a fleet takes.*K:EVENT\\[@T\\].*battery_low \\| battery_critical \\| gps_lost"),
    ("2:meteor:1@5", "'2:meteor:1@5'.*meteor"),
    ("2:battery:20@soon", "'2:battery:20@soon'.*not a number of seconds"),
])
def test_a_bad_fault_is_a_clear_value_error(fault, words):
    """Each is exit 2 in bt-exec fleet (executive/cli/fleet.py prints the ValueError)."""
    with pytest.raises(ValueError, match=words):
        simulated_runs(3, [fault], HOME, [], 10)


def test_no_home_inside_an_exclusion_zone():
    """An exclusion circle just east of home covers the first layout's (the east-west line's) eastern home: the
    homes go where a take-off is allowed."""
    east = simulated_homes(3, HOME)[2]
    fence = Geofence(shapes=(FenceShape(inclusion=False, center=east[:2], radius_m=3.0),))
    homes = simulated_homes(3, HOME, fence)
    assert all(takeoff_problem(h[:2], fence, HOME[:2]) is None for h in homes)
    assert min(distance_m(east[0], east[1], lat, lon) for lat, lon, _ in homes) > 3
    runs = simulated_runs(3, [], HOME, [], 10, geofence=fence)
    assert [v for r in runs for v in home_of(r)[:2]] == pytest.approx([v for h in homes for v in h[:2]], abs=1e-7)


def test_no_place_allowed_is_a_value_error():
    fence = Geofence(shapes=(FenceShape(inclusion=True, center=HOME[:2], radius_m=2.0),))
    with pytest.raises(ValueError, match=r"no place for 3 simulated homes 8 m apart.*inclusion circle"):
        simulated_runs(3, [], HOME, [], 10, geofence=fence)


def test_the_arguments_are_bt_exec_runs_own(tmp_path):
    for args in simulated_runs(2, ["1:battery:25@90"], HOME, ["ardupilot", "px4"], 20):
        ns = _parser("run").parse_args(["run", str(tmp_path / "m.yaml"), *args])
        assert ns.sim and ns.sim_sysid in (1, 2) and ns.speedup == 20
        assert ns.sim_home == option(args, "--sim-home")[0] and ns.sim_fault == option(args, "--sim-fault")
