"""The fleet's live page's server (executive.fleet.view) with a fake coordinator's document: the page and its
files, the document as JSON a browser parses, the token beyond loopback, a failing document answered 500 and
the page going on."""

from __future__ import annotations

import http.client
import json
import math
import threading

import pytest

pytest.importorskip("aiohttp")

from executive.api.fields import Bind
from executive.fleet.view import FleetView, colour

HOME = (-30.0720, -51.1200)
COLOURS = tuple(colour(i) for i in range(3))


def _at(east_m: float, north_m: float) -> tuple[float, float]:
    return (HOME[0] + north_m / 111_195.0,
            HOME[1] + east_m / (111_195.0 * math.cos(math.radians(HOME[0]))))


class FakeFleet:
    """A coordinator's document for three vehicles, each with its strip of a survey, moved on by ``step()``:
    at step 2 bravo drops out (battery low) and its PoIs not reached go to alpha and charlie."""

    def __init__(self) -> None:
        self.steps = 0
        self.lock = threading.Lock()

    def step(self) -> None:
        with self.lock:
            self.steps += 1

    def document(self) -> dict:
        with self.lock:
            k = self.steps
        t0 = 1766540000.0
        vehicles, events = [], [{"time": t0, "kind": "allocation",
                                 "message": "12 PoIs over 3 vehicles: makespan 412 s (one vehicle alone: 1090 s)"}]
        strips = {}
        for i, name in enumerate(("alpha", "bravo", "charlie")):
            done = min(k, 2) if name == "bravo" else k  # bravo's flight ends at step 2
            strips[name] = [{"n": 4 * i + j + 1, "lat": p[0], "lon": p[1], "reached": j < done}
                            for j, p in enumerate(_at(-150 + 150 * i + 40 * (j % 2), 60 + 60 * j) for j in range(4))]
        if k >= 2:  # bravo's PoIs not reached, 7 and 8, re-planned: 7 to alpha, 8 to charlie
            lost = strips["bravo"][2:]
            strips["bravo"] = strips["bravo"][:2]
            strips["alpha"].append(dict(lost[0], reached=k >= 4))
            strips["charlie"].append(dict(lost[1], reached=False))
        for i, name in enumerate(("alpha", "bravo", "charlie")):
            home = _at(-20 + 20 * i, 0)
            pois = strips[name]
            route = [list(home)] + [[p["lat"], p["lon"]] for p in pois] + [list(home)]
            reached = [p for p in pois if p["reached"]]
            track = [list(home)] + [[p["lat"], p["lon"]] for p in reached]
            state, reason = "flying", None
            position: list | None = [*track[-1], 30.0 + 5 * i]
            if name == "bravo" and k >= 2:
                state, reason, position = "dropped_out", "battery_low: battery below 25%", None
            if name == "charlie" and k >= 3:
                state = "paused"
            vehicles.append({"name": name, "color": COLOURS[i], "state": state, "reason": reason,
                             "page": f"http://127.0.0.1:{8471 + i}/", "position": position, "route": route,
                             "track": track, "pois": pois, "home": list(home)})
        if k >= 2:
            events += [{"time": t0 + 95, "kind": "dropout", "message": "bravo dropped out: battery_low"},
                       {"time": t0 + 96.5, "kind": "reallocation",
                        "message": "bravo's PoIs 7, 8 re-planned: 7 to alpha, 8 to charlie (1.4 s)"}]
        if k >= 3:
            events.append({"time": t0 + 120, "kind": "separation",
                           "message": "charlie paused: 12 m from alpha, 3 m below"})
            events.append({"time": t0 + 121, "kind": "pause", "message": "charlie paused"})
        return {"name": "Campus do Vale, three aircraft", "time": t0 + 10 * k, "vehicles": vehicles,
                "events": events}


def _get(url: str, path: str, headers: dict | None = None) -> tuple[int, str, str]:
    host, port = url.removeprefix("http://").rstrip("/").split(":")
    conn = http.client.HTTPConnection(host, int(port), timeout=10)
    conn.request("GET", path, headers=headers or {})
    r = conn.getresponse()
    body = r.read().decode()
    conn.close()
    return r.status, r.getheader("Content-Type") or "", body


@pytest.fixture
def view():
    fleet = FakeFleet()
    server = FleetView(fleet.document, Bind.parse("127.0.0.1:0"))
    url = server.start()
    yield server, url, fleet
    server.stop()


def test_the_page_its_files_and_the_document(view):
    _server, url, fleet = view
    assert url.startswith("http://127.0.0.1:") and url.endswith("/")
    status, kind, page = _get(url, "/")
    assert status == 200 and kind.startswith("text/html") and 'src="fleet/fleet.js"' in page
    for name, expected in (("fleet.js", "text/javascript"), ("fleet.css", "text/css")):
        status, kind, _ = _get(url, f"/fleet/{name}")
        assert status == 200 and kind.startswith(expected), name
    assert _get(url, "/fleet/secrets.txt")[0] == 404
    fleet.step()
    fleet.step()
    status, kind, body = _get(url, "/api/v1/fleet")
    doc = json.loads(body)
    assert status == 200 and kind.startswith("application/json")
    assert [v["name"] for v in doc["vehicles"]] == ["alpha", "bravo", "charlie"]
    assert doc["vehicles"][1]["state"] == "dropped_out" and doc["events"][-1]["kind"] == "reallocation"


def test_a_document_that_cannot_be_json_as_it_is_is_cleaned_and_a_failing_one_is_a_500(caplog):
    calls = []

    def document():
        calls.append(1)
        if len(calls) == 2:
            raise RuntimeError("the coordinator's bug")
        return {"name": "x", "time": float("nan"), "vehicles": [{"name": "a", "position": [1.0, 2.0, math.inf]}],
                "events": []}
    server = FleetView(document, Bind.parse("127.0.0.1:0"))
    url = server.start()
    try:
        doc = json.loads(_get(url, "/api/v1/fleet")[2])
        assert doc["time"] is None and doc["vehicles"][0]["position"] == [1.0, 2.0, None]
        assert _get(url, "/api/v1/fleet")[0] == 500 and server.internal_errors == 1
        assert _get(url, "/api/v1/fleet")[0] == 200  # and it goes on
    finally:
        server.stop()
    assert "internal error in the fleet's page" in caplog.text


def test_the_page_falls_back_on_the_servers_palette():
    from executive.fleet import page
    from executive.fleet.view import PALETTE
    script = page.asset("fleet.js")
    line = script[script.index("const PALETTE"):script.index("];", script.index("const PALETTE"))]
    assert tuple(c.strip().strip('"') for c in line.split("[", 1)[1].split(",")) == PALETTE


def test_beyond_loopback_the_document_needs_the_token_and_the_page_does_not():
    with pytest.raises(ValueError, match="needs a token"):
        FleetView(dict, Bind.parse("0.0.0.0:0"))
    token = "fleet-token-0123456789"
    server = FleetView(FakeFleet().document, Bind.parse("0.0.0.0:0"), token=token)
    url = server.start().replace("0.0.0.0", "127.0.0.1")
    try:
        assert _get(url, "/")[0] == 200 and _get(url, "/fleet/fleet.js")[0] == 200
        assert _get(url, "/api/v1/fleet")[0] == 401
        assert _get(url, "/api/v1/fleet", {"Authorization": "Bearer wrong-token-0123456789"})[0] == 401
        assert _get(url, "/api/v1/fleet", {"Authorization": f"Bearer {token}"})[0] == 200
    finally:
        server.stop()
