"""An executive already running (``api:``) flies on the layer the fleet file gives it, or nothing is released."""

from pathlib import Path
from types import SimpleNamespace

import pytest

from executive.cli import fleet as fleet_cli


def vehicle(layer=45.0):
    api = SimpleNamespace(url="https://10.0.0.12:8470", token_file=Path("bravo.token"), ca=None, fingerprint=None)
    return SimpleNamespace(name="bravo", where="fleet.yaml:9", api=api, parameters={"altitude_m": layer})


def state(altitude_m=None, home=(-30.07, -51.12)):
    return {"parameters": {} if altitude_m is None else {"altitude_m": altitude_m},
            "telemetry": {"home_lat_deg": home[0], "home_lon_deg": home[1]}}


def test_an_executive_on_its_layer_passes():
    assert fleet_cli.off_layer(vehicle(45.0), state(45.0)) is None
    assert fleet_cli.off_layer(vehicle(45.0), state(45.3)) is None


def test_an_executive_off_its_layer_is_refused_naming_both_altitudes():
    why = fleet_cli.off_layer(vehicle(45.0), state(40.0))
    assert why is not None
    assert why.startswith("fleet.yaml:9: vehicle bravo: its executive flies at altitude_m 40 m, but its layer is 45 m")
    assert "altitude_m: 40" in why


def test_an_executive_that_does_not_tell_its_altitude_is_refused():
    why = fleet_cli.off_layer(vehicle(45.0), state(None))
    assert why is not None and "does not tell its altitude_m" in why


def test_the_state_gives_the_home_and_the_layer_check(monkeypatch):
    import executive.api.client as client

    class FakeClient:
        def __init__(self, *a, **kw):
            pass

        def state(self):
            return {"telemetry": state()["telemetry"]}

        def view(self):
            return {"parameters": state(50.0)["parameters"]}

    monkeypatch.setattr(client, "ApiClient", FakeClient)
    home, why = fleet_cli._api_start(vehicle(45.0))
    assert home == pytest.approx((-30.07, -51.12))
    assert why is not None and "flies at altitude_m 50 m" in why
