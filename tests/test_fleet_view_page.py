"""The fleet's live page in a real browser (headless chromium, driven by selenium) over a fake coordinator's
document (tests/executive/fleet/test_fleet_view.py): three vehicles drawn on one map, each in its colour; a vehicle that
drops out shown as such; the re-allocation on the timeline; a link to each vehicle's own page. Screenshots go to
test-artifacts/ (fleet-view-*.png)."""

from __future__ import annotations

import pytest

pytest.importorskip("aiohttp")

from executive.api.fields import Bind
from executive.fleet.view import FleetView
from tests.browser import browser, needs_browser, shot, until
from tests.executive.fleet.test_fleet_view import COLOURS, FakeFleet

pytestmark = [pytest.mark.slow, needs_browser, pytest.mark.timeout(120)]


def _rgb(hex_colour: str) -> str:
    r, g, b = (int(hex_colour[i:i + 2], 16) for i in (1, 3, 5))
    return f"rgb({r}, {g}, {b})"


def _drawn(driver) -> dict:
    """Each vehicle as the map draws it: its route's and track's colours, its PoIs, its mark and label."""
    return driver.execute_script("""
        const out = {};
        for (const g of document.querySelectorAll('#map g.vehicle')) {
          const name = g.dataset.vehicle, mark = document.getElementById('mark-' + name);
          const route = g.querySelector('.route'), track = g.querySelector('.track');
          out[name] = {state: g.dataset.state, dropped: g.classList.contains('dropped'),
            route: route && getComputedStyle(route).stroke, track: track && getComputedStyle(track).stroke,
            track_points: track ? +track.dataset.points : 0,
            pois: [...g.querySelectorAll('.poi')].map((p) => +p.dataset.poi),
            reached: [...g.querySelectorAll('.poi.reached')].map((p) => +p.dataset.poi),
            mark: mark && getComputedStyle(mark.querySelector('circle')).fill,
            cross: mark ? mark.querySelectorAll('line.cross').length : 0,
            label: mark && mark.querySelector('text.label').textContent};
        }
        return out;""")


def _rows(driver) -> list:
    return driver.execute_script("""
        return [...document.querySelectorAll('#vehicles tbody tr')].map((tr) => ({
          name: tr.dataset.vehicle, cls: tr.className, text: tr.innerText,
          swatch: getComputedStyle(tr.querySelector('.swatch')).backgroundColor,
          link: tr.querySelector('a.name') ? tr.querySelector('a.name').href : null}));""")


def _timeline(driver) -> list:
    return driver.execute_script(
        "return [...document.querySelectorAll('#timeline li')].map((li) => [li.className, li.textContent]);")


def test_three_vehicles_in_their_colours_a_dropout_and_the_timeline(tmp_path):
    fleet = FakeFleet()
    fleet.step()
    view = FleetView(fleet.document, Bind.parse("127.0.0.1:0"))
    url = view.start()
    try:
        with browser(1400, 1000) as driver:
            driver.get(url)
            drawn = until("three vehicles drawn", lambda: (lambda d: d if len(d) == 3 else None)(_drawn(driver)), 30)
            for (name, v), colour in zip(sorted(drawn.items()), COLOURS):
                assert v["route"] == v["track"] == v["mark"] == _rgb(colour), (name, v)
                assert not v["dropped"] and v["cross"] == 0 and v["label"] == name
                assert v["reached"] == [v["pois"][0]] and v["track_points"] == 2
            assert drawn["bravo"]["pois"] == [5, 6, 7, 8]
            rows = _rows(driver)
            assert [r["name"] for r in rows] == ["alpha", "bravo", "charlie"]
            assert [r["swatch"] for r in rows] == [_rgb(c) for c in COLOURS]
            assert [r["link"] for r in rows] == [f"http://127.0.0.1:{p}/" for p in (8471, 8472, 8473)]
            assert _timeline(driver)[0][0] == "k-allocation"
            assert until("the connection said live", lambda: driver.find_element("id", "connection").text == "live")
            shot(driver, "fleet-view-flying.png")

            fleet.step()  # bravo drops out; its PoIs are re-planned over the others
            dropped = until("bravo shown dropped out", lambda: (lambda d: d if d["bravo"]["dropped"] else None)(
                _drawn(driver)), 10)
            bravo = dropped["bravo"]
            assert bravo["state"] == "dropped_out" and bravo["cross"] == 2 and bravo["label"] == "bravo (dropped out)"
            assert bravo["mark"] == "rgb(255, 255, 255)"  # hollow, crossed in its colour, at its last place
            assert bravo["pois"] == [5, 6] and bravo["reached"] == [5, 6]
            assert dropped["alpha"]["pois"] == [1, 2, 3, 4, 7] and dropped["charlie"]["pois"] == [9, 10, 11, 12, 8]
            row = next(r for r in _rows(driver) if r["name"] == "bravo")
            assert row["cls"] == "dropped" and "dropped out" in row["text"] and "battery_low" in row["text"]
            timeline = _timeline(driver)
            assert [k for k, _ in timeline] == ["k-reallocation", "k-dropout", "k-allocation"]
            assert timeline[0][1] == ("01:34:56  reallocation: bravo's PoIs 7, 8 re-planned: 7 to alpha, 8 to "
                                      "charlie (1.4 s)")
            assert "2 flying, 1 dropped out" in driver.find_element("id", "counts").text

            fleet.step()  # charlie paused for separation
            until("charlie shown paused", lambda: _drawn(driver)["charlie"]["label"] == "charlie (paused)", 10)
            assert [k for k, _ in _timeline(driver)][:2] == ["k-pause", "k-separation"]
            shot(driver, "fleet-view.png")
    finally:
        view.stop()


def test_a_silent_vehicle_is_drawn_where_it_is_predicted_with_its_uncertainty_and_said_so(tmp_path):
    fleet = FakeFleet()
    fleet.step()
    fleet.step()

    def document() -> dict:
        doc = fleet.document()
        bravo = next(v for v in doc["vehicles"] if v["name"] == "bravo")
        last = bravo["track"][-1]
        bravo["reason"] = "its executive died"
        bravo["predicted"] = {"position": [last[0] + 0.0009, last[1]], "spread_m": 22.0, "heard_s": 10.0,
                              "airborne": True}  # 100 m north of where it was last heard
        return doc

    view = FleetView(document, Bind.parse("127.0.0.1:0"))
    url = view.start()
    try:
        with browser(1400, 1000) as driver:
            driver.get(url)
            mark = until("bravo drawn predicted", lambda: driver.execute_script("""
                const m = document.getElementById('mark-bravo');
                if (!m || !m.classList.contains('predicted')) return null;
                const spread = m.querySelector('circle.spread'), cross = m.querySelector('line.cross');
                const last = document.querySelector('#map g.vehicle[data-vehicle=bravo] .track');
                const pts = last.getAttribute('points').trim().split(' ').pop().split(',').map(Number);
                return {r: +spread.getAttribute('r'), cx: +spread.getAttribute('cx'), cy: +spread.getAttribute('cy'),
                        last: pts, crosses: m.querySelectorAll('line.cross').length,
                        reckoned: !!m.querySelector('line.reckoned'), label: m.querySelector('text.label').textContent,
                        scale: document.querySelector('#map .scale text').textContent,
                        bar: +document.querySelector('#map .scale line').getAttribute('x2') -
                             +document.querySelector('#map .scale line').getAttribute('x1')};
                """), 30)
            assert mark["label"] == "bravo (predicted, \u00b122 m, heard 10 s ago)"
            assert mark["crosses"] == 2 and mark["reckoned"]
            assert mark["cy"] < mark["last"][1] - 10  # north of where it was last heard (y grows southwards)
            metres = float(mark["scale"].split()[0]) * (1000 if mark["scale"].endswith("km") else 1)
            px_per_m = mark["bar"] / metres
            assert abs(mark["r"] - max(9.0, 22.0 * px_per_m)) < 0.5
            shot(driver, "fleet-view-predicted.png")
    finally:
        view.stop()
