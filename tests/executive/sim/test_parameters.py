"""The simulator's ArduCopter parameters and the battery failsafe they drive."""

import pytest

from executive.sim.parameters import DEFAULTS, parse_assignment
from executive.sim.vehicle_model import Config, VehicleModel
from tests.executive.sim.client import M
from tests.executive.sim.models import hovering


def flying_auto(**params) -> VehicleModel:
    m = hovering(**params)
    m.set_mode("AUTO")  # no mission: AUTO is only the mode here
    m.events.clear()
    return m


def failsafes(m):
    return [f for name, f in m.events if name == "battery_failsafe"]


def test_defaults_take_no_action_as_arducopter():
    m = flying_auto()
    m.used_ah = m.cfg.capacity_ah  # the pack is empty
    m.step(15)  # past BATT_LOW_TIMER: the voltage threshold (10.5 V) holds
    assert [f["level"] for f in failsafes(m)] == ["low"] and failsafes(m)[0]["action"] == 0
    assert m.mode == "AUTO" and m.armed


def test_mah_threshold_acts_at_once_and_only_rises():
    m = flying_auto(BATT_FS_LOW_ACT=2, BATT_LOW_MAH=4000, BATT_FS_CRT_ACT=1, BATT_CRT_MAH=1000)
    m.used_ah = 1.2  # 3900 mAh left
    m.step(0.1)
    assert m.mode == "RTL" and [f["level"] for f in failsafes(m)] == ["low"]
    m.step(5)
    assert [f["level"] for f in failsafes(m)] == ["low"]  # not again
    m.used_ah = 4.2  # 900 mAh left
    m.step(0.1)
    assert m.mode == "LAND" and [f["level"] for f in failsafes(m)] == ["low", "critical"]


def test_voltage_threshold_waits_for_its_timer():
    m = flying_auto(BATT_FS_LOW_ACT=1, BATT_LOW_VOLT=12.0, BATT_LOW_TIMER=10)
    m.used_ah = 4.5
    m.step(5)
    assert m.mode == "AUTO"
    m.step(6)
    assert m.mode == "LAND"


def test_on_the_ground_a_failsafe_disarms():
    m = VehicleModel(Config(gps_delay_s=0, prearm_s=0, boot_s=0))
    m.params.update(BATT_FS_LOW_ACT=2, BATT_LOW_MAH=5000)
    m.step(0.1)
    m.arm()
    m.used_ah = 0.5
    m.step(0.1)
    assert not m.armed


def test_batt_capacity_is_what_the_remaining_charge_is_read_against():
    m = VehicleModel(Config())
    m.used_ah = 1.0
    assert round(m.remaining_pct) == round(100 * (1 - 1000 / 5100))
    m.params["BATT_CAPACITY"] = 2000
    assert m.remaining_pct == 50.0
    assert m.voltage == VehicleModel(Config(), used_ah=1.0).voltage  # the pack itself did not change


def test_params_over_mavlink(make_sim, gcs_for):
    sim = make_sim(params={"BATT_LOW_MAH": 100})
    g = gcs_for(sim)
    g.conn.mav.param_request_read_send(1, 1, b"BATT_LOW_MAH", -1)
    v = g.wait("PARAM_VALUE", 3, lambda m: m.param_id == "BATT_LOW_MAH")
    assert v.param_value == 100 and v.param_count == len(DEFAULTS)
    g.conn.mav.param_set_send(1, 1, b"BATT_FS_LOW_ACT", 2, M.MAV_PARAM_TYPE_REAL32)
    assert g.wait("PARAM_VALUE", 3, lambda m: m.param_id == "BATT_FS_LOW_ACT").param_value == 2
    assert sim.model.params["BATT_FS_LOW_ACT"] == 2
    g.conn.mav.param_set_send(1, 1, b"NO_SUCH_PARAM", 1, M.MAV_PARAM_TYPE_REAL32)
    assert g.wait("PARAM_VALUE", 1, lambda m: m.param_id == "NO_SUCH_PARAM") is None
    g.conn.mav.param_request_list_send(1, 1)
    names = set()
    while len(names) < len(DEFAULTS):
        m = g.wait("PARAM_VALUE", 3)
        assert m is not None
        names.add(m.param_id)
    assert names == set(DEFAULTS)


def test_param_assignments_are_checked():
    assert parse_assignment("batt_fs_low_act=2") == ("BATT_FS_LOW_ACT", 2.0)
    for bad in ("BATT_FS_LOW_ACT", "NOPE=1", "BATT_LOW_MAH=x"):
        with pytest.raises(ValueError, match="--param"):
            parse_assignment(bad)
