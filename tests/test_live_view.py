"""The live view in a real browser (headless chromium, driven by selenium) during simulated flights: the tree
coloured tick by tick, the vehicle and the map following the flight, the controls with the token and none
without it, the emergency banner, and a finished flight replayed with its slider. Screenshots of each state go
to test-artifacts/. The emergency's flight is also the report's (bt-exec report, rendered by chromium)."""

from __future__ import annotations

import json
import subprocess
import sys
import threading
import time

import pytest

pytest.importorskip("aiohttp")

from executive.mission.geodesy import distance_m
from tests.browser import ARTIFACTS, CHROMIUM, browser, needs_browser, node_status, shot, stroke, until
from tests.conftest import ROOT, sim_url
from tests.flights import TOKEN, ApiFlight

pytestmark = [pytest.mark.slow, needs_browser, pytest.mark.timeout(240)]
SURVEY = ROOT / "missions" / "survey.yaml"
BLUE, GREEN = "rgb(30, 136, 229)", "rgb(46, 125, 50)"  # view.css: RUNNING and SUCCESS


def _text(driver, element_id):
    return driver.execute_script("const e = document.getElementById(arguments[0]); return e ? e.textContent : null",
                                 element_id)


def _visible(driver, element_id):
    return driver.execute_script("const e = document.getElementById(arguments[0]); return !!e && !e.hidden && "
                                 "getComputedStyle(e).display !== 'none'", element_id)


def _fetch(driver, method, path, token=None):
    """A request made by the page's own origin (as a forged one from a viewer would be): its HTTP status."""
    return driver.execute_async_script("""
        const [method, path, token, done] = arguments;
        fetch(path, {method: method, headers: token ? {'Authorization': 'Bearer ' + token} : {},
                     body: method === 'POST' ? '{}' : undefined}).then(r => done(r.status), e => done(String(e)));
        """, method, path, token)


def _click(driver, selector):
    driver.execute_script("document.querySelector(arguments[0]).click()", selector)


def _confirm_and_answer(driver):
    until("the confirmation", lambda: _visible(driver, "confirm"), 10)
    _click(driver, "#confirm-yes")
    return until("the tree's answer", lambda: (driver.execute_script(
        "const a = document.getElementById('answer'); return a.className !== 'pending' && !a.hidden ? "
        "[a.className, a.textContent] : null")), 20)


def test_the_live_view_follows_a_flight_and_commands_it_with_the_token(make_sim, tmp_path):
    with browser() as driver:  # started first: the page is to see WaitStandby running (4.5 s at this speed-up)
        sim = make_sim(speedup=10, gps_delay_s=45, prearm_s=5)
        flight = ApiFlight(SURVEY, sim_url(sim), tmp_path)
        api = flight.api
        # Without the token: the page reads, shows no controls, and a forged command is refused.
        driver.get(flight.url + "/")
        assert until("WaitStandby running", lambda: node_status(driver, "WaitStandby") == "RUNNING", 20)
        assert stroke(driver, "WaitStandby") == BLUE and node_status(driver, "MonitorMission") == "INVALID"
        shot(driver, "live-view-waiting.png")
        assert not _visible(driver, "controls") and _visible(driver, "signin")
        assert _fetch(driver, "POST", "api/v1/pause") == 401
        assert _fetch(driver, "POST", "api/v1/abort", "not-the-token") == 401
        assert api.requests() == []  # nothing reached the tree
        shot(driver, "live-view-read-only.png")

        # With the token: controls, and every stage of the tree drawn.
        driver.get(flight.url + "/#token=" + TOKEN)
        until("the controls", lambda: _visible(driver, "controls"), 20)
        state = api.state()
        for node in state["tree"]:
            assert until(f"node {node['name']} drawn", lambda n=node["name"]: node_status(driver, n), 10)

        until("flying", lambda: node_status(driver, "MonitorMission") == "RUNNING", 60)
        assert node_status(driver, "UploadMission") == "SUCCESS" and stroke(driver, "UploadMission") == GREEN
        assert stroke(driver, "WaitStandby") == GREEN and stroke(driver, "MonitorMission") == BLUE
        assert "uploaded and verified 13 items" in _text(driver, "timeline")

        # The track grows and the next PoI advances.
        until("past PoI 1", lambda: driver.execute_script(
            "const n = document.querySelector('#map .poi.next'); return n && +n.dataset.poi >= 2"), 60)
        first = int(driver.execute_script("return +document.getElementById('track').dataset.points"))
        nxt = int(driver.execute_script("return +document.querySelector('#map .poi.next').dataset.poi"))
        until("the track grown", lambda: int(driver.execute_script(
            "return +document.getElementById('track').dataset.points")) > first + 3, 30)
        until("the next PoI advanced", lambda: int(driver.execute_script(
            "const n = document.querySelector('#map .poi.next'); return n ? +n.dataset.poi : 0")) > nxt, 60)
        assert driver.execute_script("return document.querySelectorAll('#map .poi.reached').length") >= nxt - 1
        shot(driver, "live-view-flying.png")

        # Pause: confirmed, accepted, and the simulator holds the vehicle; resume: it flies on.
        _click(driver, '#controls [data-action="pause"]')
        kind, text = _confirm_and_answer(driver)
        assert kind == "accepted" and text.startswith("pause accepted"), text
        held = flight.wait_for("holding", lambda s: s["telemetry"]["mode"] == "BRAKE", 20)["telemetry"]
        until("BRAKE shown", lambda: _text(driver, "v-mode") == "BRAKE", 10)
        time.sleep(1.0)
        still = api.telemetry()
        assert distance_m(held["lat_deg"], held["lon_deg"], still["lat_deg"], still["lon_deg"]) < 8
        shot(driver, "live-view-paused.png")
        _click(driver, '#controls [data-action="resume"]')
        kind, text = _confirm_and_answer(driver)
        assert kind == "accepted", text
        flight.wait_for("flying again", lambda s: s["telemetry"]["mode"] == "AUTO", 20)

        # A PoI added by a click on the map, at the map's middle (inside the route): it joins the mission.
        _click(driver, "#add-poi")
        from selenium.webdriver.common.action_chains import ActionChains
        ActionChains(driver).move_to_element(driver.find_element("id", "map")).click().perform()
        kind, text = _confirm_and_answer(driver)
        assert kind == "accepted" and "mission changed" in text, text
        until("PoI 11 on the map", lambda: driver.execute_script(
            "return !!document.querySelector('#map .poi.added[data-poi=\"11\"]')"), 20)
        shot(driver, "live-view-poi-added.png")

        # Abort (RTL) from the page: the mission's stages done, the vehicle brought home, landing watched.
        _click(driver, '#controls [data-action="abort-rtl"]')
        kind, text = _confirm_and_answer(driver)
        assert kind == "accepted" and text == "abort accepted: RTL shown", text
        until("landing", lambda: node_status(driver, "Landed") == "RUNNING", 60)  # the WaitLanded after an abort
        assert node_status(driver, "ChangeMission") == "SUCCESS" and stroke(driver, "ChangeMission") == GREEN
        assert stroke(driver, "Landed") == BLUE
        shot(driver, "live-view-landing.png")
        code, summary = flight.summary()
        until("the page told the link is gone", lambda: "reconnecting" in _text(driver, "connection"), 20)
    sim.stop()
    assert code == 1 and summary["result"] == "aborted", summary
    assert summary["reason"].startswith("aborted by request 4 (rtl) from 127.0.0.1"), summary
    assert summary["changes"]["added"] == [11] and summary["landed_at"] == "home", summary


def test_an_emergency_shows_live_and_the_flight_replays_with_its_slider_and_is_reported(make_sim, tmp_path):
    # The battery falls 15 simulated seconds after the arming, in the air whatever the start cost: timed from the
    # simulator's start (@90 at speed-up 10), a loaded machine's route planning in a worker process (5.5 s of wall
    # time in a CI rehearsal) let it fall on the ground before the mission was built, and the flight ended before
    # the page showed it.
    sim = make_sim(faults=["battery:22@armed+15"], speedup=10, gps_delay_s=20, prearm_s=5)
    tlog = tmp_path / "flight.tlog"
    flight = ApiFlight(SURVEY, sim_url(sim), tmp_path, "--tlog", str(tlog))
    with browser() as driver:
        driver.get(flight.url + "/")
        until("the banner", lambda: _visible(driver, "banner"), 90)
        banner = _text(driver, "banner")
        assert banner.startswith("EMERGENCY battery_low: ") and "25" in banner, banner
        marked = until("the emergency branch coloured", lambda: driver.execute_script(
            "return [...document.querySelectorAll('#tree .node.bt-emergency title')].map("
            "t => t.textContent.split(': ')[0])"), 10)
        assert set(marked) == {"BatteryLow", "battery_low"}, marked
        assert node_status(driver, "ReturnToLaunch") in ("RUNNING", "SUCCESS")
        shot(driver, "live-view-emergency.png")
        driver.set_window_size(390, 844)  # a phone: one column, nothing wider than the screen
        until("one column", lambda: driver.execute_script(
            "return document.documentElement.scrollWidth <= window.innerWidth + 1"), 5)
        shot(driver, "live-view-phone.png")
        code, summary = flight.summary()
    sim.stop()
    assert code == 1 and summary["emergencies"] == ["battery_low"], summary

    # The finished flight, replayed: the slider moves the tree back to its start and forth to the emergency.
    proc = subprocess.Popen([sys.executable, "-m", "executive.cli", "view", str(flight.log), "--tlog",
                             str(tmp_path / "flight.tlog"), "--api", "127.0.0.1:0"], cwd=ROOT,
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    line: list[str] = []
    reader = threading.Thread(target=lambda: line.append(proc.stdout.readline()), daemon=True)
    reader.start()
    reader.join(60)
    try:
        assert line and " at http://" in line[0], (line, proc.poll())
        url = line[0].split(" at ", 1)[1].split()[0]
        with browser() as driver:
            driver.get(url)
            until("the replay at its end", lambda: "aborted" in (_text(driver, "result") or ""), 20)
            assert _visible(driver, "replay") and not _visible(driver, "controls") and not _visible(driver, "signin")
            assert node_status(driver, "BatteryLow") == "SUCCESS" and _visible(driver, "banner")
            end_track = int(driver.execute_script("return +document.getElementById('track').dataset.points"))
            shot(driver, "view-replay-end.png")
            driver.execute_script("const s = document.getElementById('slider'); s.value = 0; "
                                  "s.dispatchEvent(new Event('input'))")
            until("the tree at its start", lambda: node_status(driver, "Preflight") == "RUNNING", 10)
            assert node_status(driver, "BatteryLow") != "SUCCESS" and not _visible(driver, "banner")
            assert node_status(driver, "MonitorMission") == "INVALID" and stroke(driver, "Preflight") == BLUE
            assert driver.execute_script("return document.getElementById('track')") is None or int(
                driver.execute_script("return +document.getElementById('track').dataset.points")) < end_track
            shot(driver, "view-replay-start.png")
            events = driver.execute_script("return document.querySelectorAll('#timeline li').length")
            driver.execute_script("const s = document.getElementById('slider'); s.value = s.max; "
                                  "s.dispatchEvent(new Event('input'))")
            until("the emergency again", lambda: node_status(driver, "BatteryLow") == "SUCCESS", 10)
            assert driver.execute_script("return document.querySelectorAll('#timeline li').length") > events
    finally:
        proc.terminate()
        proc.wait(10)
    assert proc.returncode == 0

    # Saved as one file: it opens with no server and shows the same flight.
    page = tmp_path / "flight.html"
    saved = subprocess.run([sys.executable, "-m", "executive.cli", "view", str(flight.log), "-o", str(page)],
                           capture_output=True, text=True, timeout=60, cwd=ROOT)
    assert saved.returncode == 0, saved.stderr
    text = page.read_text()
    assert "http://" not in text.replace("http://www.w3.org", "") and "<script src" not in text
    with browser() as driver:
        driver.get(page.as_uri())
        until("the saved page's replay", lambda: node_status(driver, "BatteryLow") == "SUCCESS", 20)
        assert "EMERGENCY battery_low" in _text(driver, "banner")
    data = json.loads(text.split("window.BT_EXEC_DATA = ", 1)[1].split(";</script>", 1)[0])
    assert data["recording"]["frames"] and data["view"]["tree"]["svg"].startswith("<svg")
    _the_report_of(flight.log, tlog, tmp_path / "report.html")


def _the_report_of(log, tlog, page):
    """The same flight's report (bt-exec report), rendered by headless chromium: the DOM it built and the picture
    it drew."""
    made = subprocess.run([sys.executable, "-m", "executive.cli", "report", str(log), "--tlog", str(tlog),
                           "-o", str(page)], capture_output=True, text=True, timeout=120, cwd=ROOT)
    assert made.returncode == 0, made.stderr
    text = page.read_text()
    import re  # self-contained: nothing fetched (XML namespace names are no fetches)
    assert not re.search(r"""(src|href)\s*=\s*["']?(https?:|//)|url\(\s*["']?https?:|@import|<script""", text)
    chromium = [CHROMIUM, "--headless=new", "--no-sandbox", "--disable-gpu", "--hide-scrollbars",
                "--disable-background-networking", "--window-size=1200,2600"]
    dom = subprocess.run(chromium + ["--dump-dom", page.as_uri()], capture_output=True, text=True,
                         timeout=90).stdout
    assert 'id="result" class="result-aborted">aborted<' in dom
    route = dom[dom.index('id="route"'):dom.index('id="series"')]
    assert route.count("<path") > 20 and "flown track" in route and "planned route" in route
    series = dom[dom.index('id="series"'):dom.index('id="tree"')]
    assert "battery_low_pct 25 %" in series and "geofence ceiling 120 m" in series
    assert "BatteryLow" in dom[dom.index('id="tree"'):]
    rows = dom[dom.index('id="timeline"'):]
    assert rows.count("<tr") > 20 and 'class="emergency"' in rows and "EMERGENCY battery_low" in rows
    ARTIFACTS.mkdir(exist_ok=True)
    shot_path = ARTIFACTS / "report.png"
    subprocess.run(chromium + [f"--screenshot={shot_path}", page.as_uri()], capture_output=True, timeout=90)
    import matplotlib.image
    pixels = matplotlib.image.imread(str(shot_path))
    assert pixels.shape[0] == 2600 and pixels.shape[1] == 1200
    rgb = pixels[..., :3]
    drawn = (rgb.sum(axis=2) < 2.9).mean()
    red = ((rgb[..., 0] > 0.7) & (rgb[..., 1] < 0.3) & (rgb[..., 2] < 0.3)).sum()  # the track, the result
    purple = ((abs(rgb[..., 0] - 0.58) < 0.08) & (abs(rgb[..., 1] - 0.40) < 0.08) & (abs(rgb[..., 2] - 0.74)
                                                                                     < 0.08)).sum()
    assert drawn > 0.05 and red > 200 and purple > 50, (drawn, red, purple)
