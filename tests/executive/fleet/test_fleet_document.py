"""The document the coordinator feeds the fleet's page (FLEET.md's shape), served by FleetView."""

from __future__ import annotations

import json
import urllib.request
from pathlib import Path
from types import SimpleNamespace

from executive.api.fields import Bind
from executive.fleet.coordinator import Coordinator
from executive.fleet.executives import Executive
from executive.fleet.vehicles import DROPPED_OUT, FLYING, VehicleTrack
from executive.fleet.view import FleetView
from executive.mission.types import Poi


def coordinator(tmp_path: Path) -> Coordinator:
    fleet = SimpleNamespace(name="two", path=tmp_path / "fleet.yaml", horizontal_m=15.0, layer_m=5.0)
    c = Coordinator(fleet, tmp_path)
    c.pois = [Poi(-30.07, -51.12), Poi(-30.071, -51.121), Poi(-30.072, -51.122)]
    alpha = VehicleTrack("alpha", 0, Executive("alpha", "http://127.0.0.1:8471", None), numbers=[0, 2],
                         assigned=[0, 2], reached={0}, status=FLYING)
    alpha.state = {"telemetry": {"lat_deg": -30.0705, "lon_deg": -51.1205, "alt_rel_m": 40.0, "armed": True},
                   "plan": {"route": [[-30.07, -51.12], [-30.072, -51.122]]}}
    alpha.track = [[-30.0701, -51.1201], [-30.0705, -51.1205]]
    bravo = VehicleTrack("bravo", 1, None, numbers=[1], assigned=[1], status=DROPPED_OUT,
                         reason="emergency battery_low in charge")
    c.tracks = [alpha, bravo]
    c.log.write("allocation", "3 PoIs over 2 vehicles")
    c.log.write("dropout", "bravo dropped out")
    return c


def test_the_document_has_every_vehicle_its_route_track_state_and_the_events(tmp_path: Path) -> None:
    c = coordinator(tmp_path)
    doc = c.document()
    assert doc["name"] == "two" and isinstance(doc["time"], float)
    alpha, bravo = doc["vehicles"]
    assert alpha["color"] != bravo["color"] and alpha["state"] == "flying" and alpha["page"] == "http://127.0.0.1:8471/"
    assert alpha["position"] == [-30.0705, -51.1205, 40.0] and len(alpha["route"]) == 2 and len(alpha["track"]) == 2
    assert [(p["n"], p["reached"]) for p in alpha["pois"]] == [(1, True), (3, False)]
    assert bravo["state"] == "dropped_out" and bravo["reason"].startswith("emergency") and bravo["position"] is None
    assert [e["kind"] for e in doc["events"]] == ["allocation", "dropout"]
    c.close()


def test_the_fleet_view_serves_it(tmp_path: Path) -> None:
    c = coordinator(tmp_path)
    view = FleetView(c.document, Bind.parse("127.0.0.1:0"))
    url = view.start()
    try:
        with urllib.request.urlopen(f"{url.rstrip('/')}/api/v1/fleet", timeout=10) as answer:
            served = json.loads(answer.read())
    finally:
        view.stop()
        c.close()
    assert [v["name"] for v in served["vehicles"]] == ["alpha", "bravo"]


def test_a_silent_vehicle_is_in_the_document_where_it_is_predicted_with_its_uncertainty(tmp_path: Path) -> None:
    """bravo, killed 20 s ago 300 m out on its way to its PoI 400 m north (10 m/s): predicted 200 m on."""
    from executive.fleet.reckoning import Reckoning, Stop
    from executive.schema.clock import monotonic
    from executive.sim.geometry import offset
    c = coordinator(tmp_path)
    home = (-30.072, -51.12)
    north = offset(*home, 400.0, 0.0)
    bravo = c.tracks[1]
    bravo.reason, bravo.last_ok = "its executive died", monotonic() - 20.0
    bravo.executive = Executive("bravo", "http://127.0.0.1:8472", None)
    c.silent.reckonings["bravo"] = Reckoning("bravo", 1, bravo.last_ok, *home, 100.0, 30.0,
                                             (Stop(*north, 0.0, 1), Stop(*home, 0.0)), 10.0, 2.0, home)
    doc = c.document()
    predicted = doc["vehicles"][1]["predicted"]
    assert doc["vehicles"][0]["predicted"] is None
    from executive.mission.geodesy import distance_m
    assert abs(distance_m(*home, *predicted["position"]) - 200.0) < 5.0
    assert abs(predicted["spread_m"] - (2.0 + 0.1 * 10.0 * 20.0)) < 1.0 and predicted["airborne"] is True
    assert abs(predicted["heard_s"] - 20.0) < 1.0
    bravo.last_ok = monotonic()  # heard again: no prediction
    assert c.document()["vehicles"][1]["predicted"] is None
    c.close()
