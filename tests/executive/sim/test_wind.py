"""The simulator's steady wind (SIM_WIND_SPD, SIM_WIND_DIR: SITL's own parameters), held to what ArduCopter SITL
did flying the survey in it: the same cruise speed over the ground while the air allows, slower upwind beyond,
and more current the stronger it blows."""

import math

import pytest

from executive.sim.battery import WIND_CURRENT_PER_MPS2
from executive.sim.geometry import ne_to, offset
from executive.sim.vehicle_model import VehicleModel
from tests.executive.sim.models import hovering


def speed_towards(m: VehicleModel, bearing_deg: float) -> float:
    """Ground speed flying 2 km towards ``bearing_deg``, measured over 10 s."""
    b = math.radians(bearing_deg)
    target = offset(m.lat, m.lon, 2000 * math.cos(b), 2000 * math.sin(b))
    m._target = (*target, m.alt)
    start = (m.lat, m.lon)
    for _ in range(100):
        m.step(0.1)
    return math.hypot(*ne_to(*start, m.lat, m.lon)) / 10.0


@pytest.mark.parametrize("bearing, expected", [(90, 5.0), (270, 10.0), (0, 10.0), (180, 10.0)])
def test_a_wind_of_15_from_the_east_slows_only_the_legs_into_it(bearing, expected):
    # Into it: g with |g u - W| = 20 m/s of air, so 20 - 15 = 5 m/s; downwind and across, the cruise's 10.
    assert speed_towards(hovering(SIM_WIND_SPD=15, SIM_WIND_DIR=90), bearing) == pytest.approx(expected, abs=0.05)


def test_no_wind_and_a_light_one_hold_the_cruise_speed_every_way():
    for wind in (0.0, 10.0):
        for bearing in (0, 90, 180, 270):
            assert speed_towards(hovering(SIM_WIND_SPD=wind, SIM_WIND_DIR=90), bearing) == pytest.approx(10, abs=.05)


def test_the_current_in_flight_grows_with_the_square_of_the_wind():
    calm, windy = hovering(), hovering(SIM_WIND_SPD=10)
    calm.step(1)
    windy.step(1)
    assert windy.current_a / calm.current_a == pytest.approx(1 + WIND_CURRENT_PER_MPS2 * 100)
    assert 1.10 < windy.current_a / calm.current_a < 1.12  # SITL: 21.6 A calm, 23.9 A in 10 m/s
