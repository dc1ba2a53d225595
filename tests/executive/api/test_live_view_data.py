"""What the live view is fed (executive.api.state, .recording, .page and the server's page routes): stage events as
the timeline tells them, a thinned track, PoIs numbered for the flight, changes sent as diffs, a flight log
replayed as the same document, and the page's files served without a token while its data is not."""

from __future__ import annotations

import dataclasses
import gzip
import http.client
import json

import py_trees
import pytest

pytest.importorskip("aiohttp")

from executive.api import page
from executive.api.fields import Bind
from executive.api.recording import recording
from executive.api.server import ApiServer
from executive.api.state import TRACK_KEPT, FlightState, diff, sections
from executive.mavlink.mission_items import MissionItem
from executive.mission.changes import MissionChanges
from executive.mission.progress import Progress
from executive.mission.types import MissionPlan
from executive.review.render import Diagram
from executive.tree.flight_log import jsonable
from executive.tree.requests import RequestInbox
from tests.fakes import flying

TOKEN = "0123456789abcdef-token"
S = py_trees.common.Status


class _Leaf(py_trees.behaviour.Behaviour):
    def __init__(self, name, branch=None):
        super().__init__(name)
        self.branch, self.next = branch, S.RUNNING

    def update(self):
        self.feedback_message = f"{self.name} says {self.next.value}"
        return self.next


def _tree():
    low = _Leaf("BatteryLow", branch="battery_low")
    low.next = S.FAILURE
    upload = _Leaf("UploadMission")
    root = py_trees.composites.Selector("Survey", memory=False, children=[
        low, py_trees.composites.Sequence("Mission", memory=True, children=[upload])])
    return root, low, upload


def test_a_leafs_new_status_is_a_stage_event_and_a_quiet_emergency_condition_is_none():
    root, low, upload = _tree()
    state = FlightState("m")
    root.tick_once()
    state.update(root, flying(), {})
    upload.next = S.SUCCESS
    root.tick_once()
    state.update(root, flying(), {})
    low.next = S.SUCCESS
    root.tick_once()
    state.update(root, flying(), {})
    stages = [e["message"] for e in state.events_after(0) if e["kind"] == "stage"]
    assert stages == ["UploadMission started: UploadMission says RUNNING",
                      "UploadMission done: UploadMission says SUCCESS", "BatteryLow fired: BatteryLow says SUCCESS"]


def test_the_track_keeps_a_point_per_two_metres_and_halves_its_detail_beyond_its_length():
    state = FlightState("m")
    root, _, _ = _tree()
    t0 = flying()
    for i in range(10):  # 0.5 m apart: one point in four
        state.update(root, dataclasses.replace(t0, time=t0.time + i, lat_deg=t0.lat_deg + i * 0.5 / 111_320), {})
    assert len(state.track) == 3 and state.track[0][0] == 0
    for i in range(TRACK_KEPT + 10):
        state.update(root, dataclasses.replace(t0, time=t0.time + i, lat_deg=t0.lat_deg + i * 3 / 111_320), {})
    assert TRACK_KEPT // 2 <= len(state.track) <= TRACK_KEPT
    assert state.track_after(state.track[-2][0]) == [state.track[-1]]


def _plan():
    items = tuple(MissionItem.at(16, -30.0 + k * 1e-3, -51.0, 40.0) for k in range(4))
    return MissionPlan(items=items, poi_seqs=(1, 2, 3), end_seq=3, home_slot=True)


def test_the_plan_and_progress_number_each_poi_as_the_flight_does():
    plan = _plan()
    changes = MissionChanges(ids=(4, 7, 11), done=(1, 2, 3), added=(11,))
    progress = Progress(pois_reached=1, pois_total=3, current_seq=2, reached=(1,))
    known: dict = {}
    out = sections({"mission_plan": jsonable(plan), "mission_changes": jsonable(changes),
                    "progress": jsonable(progress), "emergency": ["battery_low"]}, known)
    assert [p["n"] for p in out["plan"]["pois"]] == [4, 7, 11]
    assert out["plan"]["pois"][0]["lat"] == pytest.approx(-29.999) and len(out["plan"]["route"]) == 3  # not home
    assert out["progress"]["reached"] == [1, 2, 3, 4] and out["progress"]["next"] == 7
    assert out["progress"]["pois_total"] == 6 and out["progress"]["added"] == [11]
    assert out["emergency"] == {"fired": ["battery_low"], "in_charge": "battery_low"}
    # live, from the objects, the same
    state = FlightState("m")
    root, _, _ = _tree()
    state.update(root, flying(), {"mission_plan": plan, "mission_changes": changes, "progress": progress,
                                  "emergency": ("battery_low",)})
    doc = state.document()
    assert {k: doc[k] for k in ("plan", "progress", "emergency")} == json.loads(json.dumps(out))
    # PoI 4 reached, the rest planned again without it: it stays on the map as flown under an earlier plan
    later = sections({"mission_plan": jsonable(dataclasses.replace(plan, poi_seqs=(2, 3))),
                      "mission_changes": jsonable(dataclasses.replace(changes, ids=(7, 11), done=(1, 2, 3, 4)))},
                     known)
    assert [p["n"] for p in later["plan"]["pois"]] == [7, 11] and [p["n"] for p in later["plan"]["earlier"]] == [4]


def test_with_no_change_the_plan_and_progress_number_each_poi_as_the_file_does_through_the_route():
    # PlanRoute flies the file's PoIs 2, 1, 3: Progress counts in flight order, the API (as the summary) in the
    # file's. A fleet's coordinator maps these numbers to its own PoIs: by flight order it took the vehicle's
    # first three in the file for reached, and a PoI nobody flew was never re-planned (fleet seed 7, mission 10).
    from executive.mission.route.solver import RoutePlan
    route = RoutePlan(order=(1, 0, 2), length_m=300.0, closed=True, method="exact")
    progress = Progress(pois_reached=2, pois_total=3, current_seq=3, reached=(1, 2))
    out = sections({"mission_plan": jsonable(_plan()), "route": jsonable(route), "progress": jsonable(progress)})
    assert [p["n"] for p in out["plan"]["pois"]] == [2, 1, 3]
    assert out["progress"]["reached"] == [1, 2] and out["progress"]["next"] == 3
    first = sections({"route": jsonable(route), "progress": jsonable(dataclasses.replace(progress, reached=(1,)))})
    assert first["progress"]["reached"] == [2] and first["progress"]["next"] == 1
    unplanned = sections({"progress": jsonable(dataclasses.replace(progress, reached=(1,)))})
    assert unplanned["progress"]["reached"] == [1] and unplanned["progress"]["next"] == 2


def test_changes_send_only_the_nodes_and_telemetry_fields_that_changed():
    before = {"telemetry": {"a": 1, "b": 2}, "tree": [{"s": 1}, {"s": 2}], "progress": {"x": 1}}
    after = {"telemetry": {"a": 1, "b": 3}, "tree": [{"s": 1}, {"s": 5}], "progress": {"x": 2}}
    assert diff(after, before) == {"telemetry": {"b": 3}, "tree": {"1": {"s": 5}}, "progress": {"x": 2}}
    assert diff(after, None) is after and diff(after, after) == {}


def _log(tmp_path):
    """A flight log as the runner writes one: a header, then ticks with what changed."""
    nodes = [{"name": "Survey", "class": "Selector", "parent": None, "leaf": False, "branch": None},
             {"name": "BatteryLow", "class": "BatteryLow", "parent": "Survey", "leaf": True,
              "branch": "battery_low"},
             {"name": "UploadMission", "class": "UploadMission", "parent": "Survey", "leaf": True, "branch": None}]
    lines = [
        {"t": 0.0, "time": 1000.0, "tick": 0, "header": {"mission": "m", "nodes": nodes, "parameters": {
            "battery_low_pct": 25.0, "route": "best"}, "fence": {"shapes": [], "rally": [[-30.0, -51.0, 20.0]]}}},
        {"t": 0.1, "time": 1000.1, "tick": 1, "nodes": {"Survey": "RUNNING", "UploadMission": "RUNNING"},
         "feedback": {"UploadMission": "uploading 4 items"}, "telemetry": {"lat_deg": -30.0, "lon_deg": -51.0},
         "blackboard": {"transfer_progress": [1, 4]}},
        {"t": 0.2, "time": 1000.2, "tick": 2, "nodes": {"UploadMission": "SUCCESS"},
         "telemetry": {"lat_deg": -30.001}, "blackboard": {"mission_plan": jsonable(_plan())}},
        {"t": 0.3, "time": 1000.3, "tick": 3, "nodes": {"BatteryLow": "SUCCESS"},
         "feedback": {"BatteryLow": "battery below 25%"}, "blackboard": {"emergency": ["battery_low"]},
         "events": [{"time": 1000.29, "logger": "emergency", "level": "WARNING", "message": "EMERGENCY"}]},
        {"t": 0.4, "time": 1000.4, "tick": 4, "summary": {"result": "aborted", "reason": "battery low"}},
    ]
    path = tmp_path / "flight.jsonl"
    path.write_text("".join(json.dumps(line) + "\n" for line in lines))
    return path


def _fold(frames, upto):
    doc = json.loads(json.dumps(frames[0]["changes"]))
    for f in frames[1:upto + 1]:
        for k, v in f["changes"].items():
            if k == "tree" and isinstance(v, dict):
                for i, node in v.items():
                    doc["tree"][int(i)] = node
            elif k == "telemetry" and doc.get("telemetry"):
                doc["telemetry"].update(v)
            else:
                doc[k] = v
    return doc


def test_a_flight_log_replays_as_frames_of_the_live_document(tmp_path):
    rec = recording(_log(tmp_path))
    frames = rec["frames"]
    assert [f["tick"] for f in frames] == [1, 2, 3, 4] and frames[0]["t"] == 0.1
    first, third = _fold(frames, 0), _fold(frames, 2)
    assert [n["status"] for n in first["tree"]] == ["RUNNING", "INVALID", "RUNNING"]
    assert first["progress"]["transfer"] == [1, 4] and first["plan"] is None
    assert [n["status"] for n in third["tree"]] == ["RUNNING", "SUCCESS", "SUCCESS"]
    assert third["emergency"]["in_charge"] == "battery_low" and third["tree"][1]["feedback"] == "battery below 25%"
    assert [p["n"] for p in third["plan"]["pois"]] == [1, 2, 3] and third["telemetry"]["lat_deg"] == -30.001
    assert rec["track"] == [[0.1, -30.0, -51.0], [0.2, -30.001, -51.0]]
    assert rec["view"]["parameters"] == {"battery_low_pct": 25.0} and rec["view"]["fence"]["rally"]
    assert rec["summary"]["result"] == "aborted" and rec["view"]["started"] == 1000.0
    kinds = [(e["kind"], e["message"]) for e in rec["events"]]
    assert ("stage", "UploadMission started: uploading 4 items") in kinds and ("emergency", "EMERGENCY") in kinds
    assert ("stage", "BatteryLow fired: battery below 25%") in kinds
    assert rec["diagram"]["ids"] == {"Survey": "n0", "BatteryLow": "n1", "UploadMission": "n2"}


def test_the_saved_page_holds_the_flight_and_no_text_of_it_can_end_its_script(tmp_path):
    rec = recording(_log(tmp_path))
    rec["events"].append({"n": 99, "t": 0.4, "time": 1000.4, "kind": "log", "message": "</script><b>x</b>"})
    text = page.standalone(dict(rec["view"], mode="replay", tree=page.tree_drawing(rec["diagram"])), rec)
    assert text.count("</script>") == 2 and "<script src" not in text and '<link rel="stylesheet"' not in text
    data = json.loads(text.split("window.BT_EXEC_DATA = ", 1)[1].split(";</script>", 1)[0])
    assert data["recording"]["events"][-1]["message"] == "</script><b>x</b>"


def _get(url, path, headers=None):
    host, port = url.removeprefix("http://").split(":")
    conn = http.client.HTTPConnection(host, int(port), timeout=10)
    conn.request("GET", path, headers=headers or {})
    r = conn.getresponse()
    data = r.read()
    conn.close()
    return r.status, dict(r.getheaders()), data


def test_the_page_is_served_to_anyone_and_its_data_only_with_the_token_beyond_loopback():
    root, _, _ = _tree()
    diagram = Diagram('digraph { n0 [id="n0" label="Survey"] }', {"Survey": "n0"})
    state = FlightState("m", parameters={"battery_low_pct": 25, "route": "best"}, fence={"shapes": []},
                        diagram=diagram)
    state.update(root, flying(), {})
    server = ApiServer(state, RequestInbox(), Bind.parse("0.0.0.0:0"), TOKEN)
    url = "http://127.0.0.1:" + server.start().rsplit(":", 1)[1]
    try:
        status, headers, body = _get(url, "/", {"Accept-Encoding": "gzip"})
        assert status == 200 and headers["Content-Type"].startswith("text/html")
        assert b"view/view.js" in gzip.decompress(body)
        status, headers, body = _get(url, "/view/view.js")
        assert status == 200 and headers["Content-Type"].startswith("text/javascript") and b"WebSocket" in body
        assert _get(url, "/view/secrets.txt")[0] == 404
        for path in ("/api/v1/view", "/api/v1/track", "/api/v1/state"):
            assert _get(url, path)[0] == 401, path
        auth = {"Authorization": f"Bearer {TOKEN}"}
        status, _, body = _get(url, "/api/v1/view", auth)
        view = json.loads(body)
        assert status == 200 and view["mode"] == "live" and view["writes"] and view["authorised"]
        assert view["parameters"] == {"battery_low_pct": 25} and "Survey" in [n["name"] for n in view["nodes"]]
        assert view["tree"]["ids"] == {"Survey": "n0"}
        assert view["tree"]["svg"] is None or 'id="n0"' in view["tree"]["svg"]
        status, _, body = _get(url, "/api/v1/track?after=-1", auth)
        assert status == 200 and len(json.loads(body)) == 1
        status, _, body = _get(url, "/api/v1/track?after=soon", auth)
        assert status == 400 and json.loads(body)["field"] == "after"
    finally:
        server.stop()


def test_a_replay_serves_its_recording_and_takes_no_command(tmp_path):
    rec = recording(_log(tmp_path))
    server = ApiServer(FlightState("m"), RequestInbox(), Bind.parse("127.0.0.1:0"), None, recording=rec)
    url = server.start()
    try:
        view = json.loads(_get(url, "/api/v1/view")[2])
        assert view["mode"] == "replay" and not view["writes"] and not view["authorised"]
        assert json.loads(_get(url, "/api/v1/recording")[2])["frames"] == json.loads(json.dumps(rec["frames"]))
        host, port = url.removeprefix("http://").split(":")
        conn = http.client.HTTPConnection(host, int(port), timeout=10)
        conn.request("POST", "/api/v1/pause", body=b"{}")
        assert conn.getresponse().status in (401, 404, 405)
        conn.close()
    finally:
        server.stop()


def _serving():
    """A tree ticked once, its state, and the API serving it on loopback."""
    root, _, upload = _tree()
    state = FlightState("m")
    root.tick_once()
    state.update(root, flying(), {})
    server = ApiServer(state, RequestInbox(), Bind.parse("127.0.0.1:0"), TOKEN)
    return root, upload, state, server, server.start()


def test_a_viewer_that_reconnects_gets_the_state_and_the_timeline_at_once():
    import asyncio
    import logging

    import aiohttp
    root, upload, state, server, url = _serving()
    logger = logging.getLogger("bt_exec.mission")
    logger.setLevel(logging.INFO)

    async def first_messages(n):
        async with aiohttp.ClientSession() as session, session.ws_connect(f"{url}/api/v1/stream") as ws:
            return [json.loads((await ws.receive(timeout=5)).data) for _ in range(n)]
    try:
        before = asyncio.run(first_messages(2))  # the state, and the stage event of the first tick
        assert before[0]["type"] == "state" and before[1]["type"] == "events"
        version = before[0]["state"]["version"]
        # while no viewer is connected, the flight goes on
        upload.next = S.SUCCESS
        root.tick_once()
        state.update(root, flying(alt_rel_m=55.0), {})
        logger.info("mission upload accepted after 0.01 s (13/13 items)")
        again = asyncio.run(first_messages(2))
        assert again[0]["state"]["version"] > version and again[0]["state"]["telemetry"]["alt_rel_m"] == 55.0
        assert [n["status"] for n in again[0]["state"]["tree"] if n["name"] == "UploadMission"] == ["SUCCESS"]
        messages = [e["message"] for e in again[1]["events"]]
        assert messages[-2:] == ["UploadMission done: UploadMission says SUCCESS",
                                 "mission upload accepted after 0.01 s (13/13 items)"]
    finally:
        logger.setLevel(logging.NOTSET)
        server.stop()


def test_a_bug_in_one_round_of_the_stream_is_logged_and_the_streams_go_on(caplog):
    import asyncio

    import aiohttp
    root, _, state, server, url = _serving()
    made = state.document
    calls = {"n": 0}

    def document():
        calls["n"] += 1
        if calls["n"] == 2:  # the first round after the viewer joined
            raise RuntimeError("a bug")
        return made()
    state.document = document

    async def watch():
        async with aiohttp.ClientSession() as session, session.ws_connect(f"{url}/api/v1/stream") as ws:
            assert json.loads((await ws.receive(timeout=5)).data)["type"] == "state"
            for alt in (50.0, 60.0):
                state.update(root, flying(alt_rel_m=alt), {})
                await asyncio.sleep(0.5)
            while True:
                msg = json.loads((await ws.receive(timeout=5)).data)
                if msg["type"] == "changes" and msg["changes"].get("telemetry", {}).get("alt_rel_m") == 60.0:
                    return
    try:
        asyncio.run(watch())
        assert server.internal_errors == 1 and "internal error in the onboard API's stream" in caplog.text
    finally:
        server.stop()
