"""The onboard API (executive.api): reads, writes answered by the tree, the token, bad requests named, a flood
limited, the WebSocket stream, and no request that can break it (a property test)."""

from __future__ import annotations

import asyncio
import http.client
import json
import logging
import threading
import time

import py_trees
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

pytest.importorskip("aiohttp")

from executive.api.client import ApiClient, ApiError
from executive.api.fields import Bind, read_token
from executive.api.server import ApiServer
from executive.api.state import FlightState
from executive.schema.ports import Port
from executive.tree.requests import RequestInbox, RequestKind
from tests.fakes import flying

TOKEN = "0123456789abcdef-token"


class _Tree:
    """Stands for the runner and the tree: answers every request (adds of PoIs west of -60 refused)."""

    def __init__(self, inbox: RequestInbox, answer: bool = True) -> None:
        self.inbox, self.answer, self.seen = inbox, answer, []
        self._stop = threading.Event()
        threading.Thread(target=self._run, daemon=True).start()

    def _run(self) -> None:
        while not self._stop.wait(0.01):
            for req in self.inbox.take():
                self.seen.append(req)
                if not self.answer:
                    continue
                if req.kind is RequestKind.ADD_POIS and any(p.lon < -60 for p in req.pois):
                    req.refuse("not enough battery")
                else:
                    req.accept("done")

    def stop(self) -> None:
        self._stop.set()


def _root():
    root = py_trees.composites.Sequence("Mission", memory=True,
                                        children=[py_trees.behaviours.Running("MonitorMission")])
    root.tick_once()
    return root


@pytest.fixture
def api():
    state = FlightState("survey", {"target_seen": Port("target_seen", bool, False, "seen")})
    state.update(_root(), flying(), {})
    inbox = RequestInbox()
    server = ApiServer(state, inbox, Bind.parse("127.0.0.1:0"), TOKEN)
    url = server.start()
    tree = _Tree(inbox)
    yield server, ApiClient(url, token=TOKEN), tree
    tree.stop()
    server.stop()


def _raw(url: str, method: str, path: str, body: bytes | None = None, headers: dict | None = None):
    host, port = url.removeprefix("http://").split(":")
    conn = http.client.HTTPConnection(host, int(port), timeout=10)
    conn.request(method, path, body=body, headers=headers or {})
    r = conn.getresponse()
    data = r.read()
    conn.close()
    return r.status, data


def test_reads_give_the_last_ticks_state(api):
    _server, client, _ = api
    state = client.state()
    assert state["mission"] == "survey" and state["telemetry"]["mode"] == "AUTO"
    assert state["tree"][0] == {"name": "MonitorMission", "class": "Running", "parent": "Mission", "leaf": True,
                                "branch": None, "status": "RUNNING", "feedback": "running"}
    assert state["inputs"]["target_seen"]["value"] is False and state["emergency"]["in_charge"] is None
    assert client.telemetry()["armed"] is True and client.tree()[1]["name"] == "Mission"


def test_writes_are_answered_by_the_tree_accepted_or_refused_with_the_reason(api):
    _server, client, tree = api
    ok = client.add_poi(-30.07, -51.11, alt=30, name="smoke")
    assert ok.status == 200 and ok.accepted and ok.reason == "done"
    assert tree.seen[-1].pois[0].name == "smoke" and tree.seen[-1].pois[0].alt == 30.0
    refused = client.add_pois([{"lat": -30.07, "lon": -61.0}])
    assert refused.status == 409 and refused.verdict == "refused" and refused.reason == "not enough battery"
    assert client.pause().accepted and client.resume().accepted and client.skip(3).accepted
    assert client.abort("land").accepted and tree.seen[-1].action == "land"
    assert client.set_input("target_seen", True).accepted and tree.seen[-1].value is True
    assert client.request(ok.body["id"])["verdict"] == "accepted"


def test_an_answer_the_tree_has_not_given_yet_is_pending(api):
    _server, client, tree = api
    tree.answer = False
    answer = client.pause(wait_s=0.2)
    assert answer.status == 202 and answer.verdict == "pending"


def test_writes_need_the_token_and_a_wrong_one_is_refused(api):
    server, _client, tree = api
    status, body = _raw(server.url, "POST", "/api/v1/pause", b"{}")
    assert status == 401 and b"valid token" in body
    status, _ = _raw(server.url, "POST", "/api/v1/pause", b"{}", {"Authorization": "Bearer " + "x" * 22})
    assert status == 401 and not tree.seen
    assert _raw(server.url, "GET", "/api/v1/state")[0] == 200  # reads on loopback need none


@pytest.mark.parametrize("path, body, field", [
    ("/api/v1/pois", b"{nope", "body"),
    ("/api/v1/pois", b"[1, 2]", "body"),
    ("/api/v1/pois", b'{"lat": 91, "lon": 0}', "lat"),
    ("/api/v1/pois", b'{"lat": 10}', "lon"),
    ("/api/v1/pois", b'{"lat": 0, "lon": 0}', "lat"),
    ("/api/v1/pois", b'{"pois": [{"lat": 1, "lon": 1}, {"lat": 1, "lon": "east"}]}', "pois[1].lon"),
    ("/api/v1/pois", b'{"lat": 1, "lon": 1, "colour": "red"}', "colour"),
    ("/api/v1/pois", b'{"pois": []}', "pois"),
    ("/api/v1/pois", b'{"lat": 1, "lon": 1, "wait_s": 99}', "wait_s"),
    ("/api/v1/pois/zero/skip", b"{}", "n"),
    ("/api/v1/abort", b'{"action": "crash"}', "action"),
    ("/api/v1/inputs/target_seen", b'{"val": true}', "value"),
    ("/api/v1/pause", b'{"for_s": 0}', "for_s"),
    ("/api/v1/pause", b'{"for_s": 601}', "for_s"),
    ("/api/v1/pause", b'{"for_s": "10"}', "for_s"),
    ("/api/v1/pause", b'{"for_s": true}', "for_s"),
    ("/api/v1/pause", b'{"lease": 10}', "lease"),
    ("/api/v1/pause", b'{"holder": ""}', "holder"),
    ("/api/v1/pause", b'{"holder": "the fleet"}', "holder"),
    ("/api/v1/pause", b'{"holder": 7}', "holder"),
    ("/api/v1/resume", b'{"holder": "x/y"}', "holder"),
    ("/api/v1/resume", b'{"all": "yes"}', "all"),
    ("/api/v1/resume", b'{"every": true}', "every"),
])
def test_a_bad_request_is_a_400_naming_the_field(api, path, body, field):
    server, _, tree = api
    status, data = _raw(server.url, "PUT" if "inputs" in path else "POST", path, body,
                        {"Authorization": f"Bearer {TOKEN}"})
    assert status == 400 and json.loads(data)["field"] == field, data
    assert not tree.seen


def test_a_flood_is_limited_and_the_api_goes_on(api):
    server, client, _ = api
    codes = [_raw(server.url, "GET", "/api/v1/telemetry")[0] for _ in range(60)]
    assert 429 in codes and codes[:30] == [200] * 30
    time.sleep(0.5)
    assert client.telemetry()["armed"] is True


def test_beyond_loopback_a_token_is_needed_even_to_read(tmp_path):
    state, inbox = FlightState(), RequestInbox()
    with pytest.raises(ValueError, match="beyond loopback needs a token"):
        ApiServer(state, inbox, Bind.parse("0.0.0.0:0"))
    server = ApiServer(state, inbox, Bind.parse("0.0.0.0:0"), TOKEN)
    url = server.start()
    try:
        port = url.rsplit(":", 1)[1]
        assert _raw(f"http://127.0.0.1:{port}", "GET", "/api/v1/state")[0] == 401
        assert ApiClient(f"http://127.0.0.1:{port}", token=TOKEN).state()["version"] == 0
    finally:
        server.stop()
    (tmp_path / "short").write_text("abc\n")
    with pytest.raises(ValueError, match="at least 16 characters"):
        read_token(tmp_path / "short")


def test_a_token_in_the_url_is_taken_on_the_stream_only(tmp_path):
    """Tokens in URLs end up in logs: ?token= is for the browser's WebSocket, which cannot send the header."""
    import aiohttp
    state, inbox = FlightState("m"), RequestInbox()
    tree = _Tree(inbox)
    server = ApiServer(state, inbox, Bind.parse("0.0.0.0:0"), TOKEN)  # beyond loopback: reads need it too
    url = server.start().replace("0.0.0.0", "127.0.0.1")
    try:
        assert _raw(url, "POST", f"/api/v1/pause?token={TOKEN}", b"{}")[0] == 401
        assert _raw(url, "PUT", f"/api/v1/inputs/x?token={TOKEN}", b'{"value": 1}')[0] == 401
        assert _raw(url, "GET", f"/api/v1/state?token={TOKEN}")[0] == 401
        assert tree.seen == []
        assert _raw(url, "POST", "/api/v1/pause", b"{}", {"Authorization": f"Bearer {TOKEN}"})[0] == 200

        async def stream(query: str) -> str:
            async with aiohttp.ClientSession() as session:
                try:
                    async with session.ws_connect(f"{url}/api/v1/stream{query}") as ws:
                        return json.loads((await ws.receive(timeout=5)).data)["type"]
                except aiohttp.WSServerHandshakeError as exc:
                    return str(exc.status)
        assert asyncio.run(stream(f"?token={TOKEN}")) == "state"
        assert asyncio.run(stream("")) == "401"
    finally:
        tree.stop()
        server.stop()


def test_one_default_api_port_for_the_server_the_clients_and_the_view():
    from executive.cli import control, view
    from executive.cli.main import _parser
    def command(name):
        return _parser(name)._subparsers._group_actions[0].choices[name]
    commands = {"run": command("run"), "view": command("view")}
    run = commands["run"].parse_args(["m.yaml", "--api", "--sim"])
    assert run.api == "127.0.0.1:8470" and run.sim  # --api alone
    assert commands["run"].parse_args(["m.yaml", "--api", "0.0.0.0:9000"]).api == "0.0.0.0:9000"
    assert commands["run"].parse_args(["m.yaml"]).api is None
    assert commands["view"].parse_args(["f.jsonl"]).api == "127.0.0.1:8470"
    assert control.DEFAULT_API == "http://127.0.0.1:8470" and view.DEFAULT_BIND == "127.0.0.1:8470"


def test_a_unix_socket_serves_the_same(tmp_path):
    sock = tmp_path / "api.sock"
    server = ApiServer(FlightState("m"), RequestInbox(), Bind.parse(f"unix:{sock}"), TOKEN)
    server.start()
    try:
        assert ApiClient(f"unix:{sock}").state()["mission"] == "m"
        with pytest.raises(ApiError, match="401"):
            ApiClient(f"unix:{sock}").pause()
    finally:
        server.stop()


def test_the_stream_sends_the_state_then_changes_and_events(api, caplog):
    import aiohttp
    caplog.set_level(logging.INFO, logger="bt_exec.changes")  # as the CLI sets bt-exec's loggers
    server, _, _ = api
    state = server.state
    root = _root()

    async def watch():
        async with aiohttp.ClientSession() as session, session.ws_connect(f"{server.url}/api/v1/stream") as ws:
            first = json.loads((await ws.receive(timeout=5)).data)
            assert first["type"] == "state" and first["state"]["mission"] == "survey"
            root.children[0].feedback_message = "3/10 PoIs reached"
            state.update(root, flying(alt_rel_m=41.0), {})
            logging.getLogger("bt_exec.changes").info("request 9 accepted")
            # The events may come in more than one message (the update's own, then the log's): read on until
            # the logged one has come, or the 5 s receive times out.
            changes, events = None, []
            while changes is None or not any(e["message"] == "request 9 accepted" for e in events):
                msg = json.loads((await ws.receive(timeout=5)).data)
                if msg["type"] == "changes" and changes is None:
                    changes = msg["changes"]
                elif msg["type"] == "events":
                    events += msg["events"]
            return changes

    changes = asyncio.run(watch())
    assert changes["tree"] == {"0": {"name": "MonitorMission", "class": "Running", "parent": "Mission",
                                     "leaf": True, "branch": None, "status": "RUNNING",
                                     "feedback": "3/10 PoIs reached"}}
    assert changes["telemetry"]["alt_rel_m"] == 41.0


METHODS = st.sampled_from(["GET", "POST", "PUT", "DELETE", "PATCH", "HEAD"])
PATHS = st.one_of(st.sampled_from(["/api/v1/state", "/api/v1/pois", "/api/v1/pois/3/skip", "/api/v1/pause",
                                   "/api/v1/resume", "/api/v1/abort", "/api/v1/inputs/target_seen",
                                   "/api/v1/requests/1", "/api/v1/requests/x", "/api/v1/stream", "/"]),
                  st.text(st.characters(min_codepoint=33, max_codepoint=126), max_size=40).map(lambda t: "/" + t))
JSON = st.recursive(st.none() | st.booleans() | st.floats(allow_nan=True) | st.integers() | st.text(max_size=20),
                    lambda kids: st.lists(kids, max_size=4) | st.dictionaries(
                        st.sampled_from(["lat", "lon", "alt", "pois", "value", "action", "wait_s", "name",
                                         "hold_s", "photo", "x"]), kids, max_size=5), max_leaves=12)
BODIES = st.one_of(st.none(), st.binary(max_size=200),
                   JSON.map(lambda v: json.dumps(v, allow_nan=True).encode()))


@settings(max_examples=150, deadline=None, derandomize=True,
          suppress_health_check=[HealthCheck.function_scoped_fixture, HealthCheck.too_slow])
@given(METHODS, PATHS, BODIES, st.booleans())
def test_no_request_breaks_the_api(api, method, path, body, with_token):
    server, client, _ = api
    server._buckets.clear()  # the rate limit is another test's
    headers = {"Authorization": f"Bearer {TOKEN}"} if with_token else {}
    if body is not None:
        headers["Content-Type"] = "application/json"
    try:
        status, _ = _raw(server.url, method, path, body, headers)
    except http.client.HTTPException:
        status = 0  # the server closed a request it could not parse: not an answer, and not a crash
    assert status != 500 and server.internal_errors == 0, (method, path, body)
    assert client.telemetry()["armed"] is True  # still serving


def test_an_input_of_the_wrong_type_or_name_is_bad_input_before_the_tree_sees_it(api, tmp_path, capsys):
    from executive.cli.main import main
    server, client, tree = api
    token = tmp_path / "token"
    token.write_text(TOKEN + "\n")
    common = ["--api", server.url, "--api-token", str(token)]
    assert main(["input", "target_seen", "maybe", *common]) == 2
    assert "400 value: target_seen must be true or false, not 'maybe'" in capsys.readouterr().err
    assert main(["input", "drop_zone_clear", "true", *common]) == 2
    assert "400 name: the tree declares no input 'drop_zone_clear' (its inputs: target_seen)" in \
        capsys.readouterr().err
    with pytest.raises(ApiError) as refused:
        client.set_input("target_seen", 3)
    assert refused.value.status == 400 and refused.value.body["field"] == "value"
    assert tree.seen == []


def test_the_cli_commands_say_the_verdict_and_exit_by_it(api, tmp_path, capsys):
    from executive.cli.main import main
    server, _, tree = api
    token = tmp_path / "token"
    token.write_text(TOKEN + "\n")
    common = ["--api", server.url, "--api-token", str(token)]
    assert main(["poi", "add", "--lat", "-30.07", "--lon", "-51.11", "--name", "smoke", *common]) == 0
    assert capsys.readouterr().out.startswith("request 1 accepted: done")
    assert tree.seen[-1].pois[0].name == "smoke"
    assert main(["poi", "add", "--lat", "-30.07", "--lon", "-61.5", *common]) == 1
    assert "refused: not enough battery" in capsys.readouterr().out
    assert main(["poi", "skip", "4", *common]) == 0 and tree.seen[-1].poi == 4
    assert main(["abort", "--action", "land", *common, "--json"]) == 0
    assert json.loads(capsys.readouterr().out.splitlines()[-1])["action"] == "land"
    assert main(["input", "target_seen", "true", *common]) == 0 and tree.seen[-1].value is True
    seen = len(tree.seen)
    assert main(["poi", "add", "--lat", "95", "--lon", "0", *common]) == 2  # checked here, never sent
    assert "bt-exec: --lat: must be a number from -90 to 90, not 95.0" in capsys.readouterr().err
    assert len(tree.seen) == seen
    assert main(["pause", "--api", server.url]) == 1  # no token: read-only
    assert "401" in capsys.readouterr().err
    assert main(["resume", "--api", "http://127.0.0.1:9", "--api-token", str(token)]) == 3
    assert "no onboard API at http://127.0.0.1:9" in capsys.readouterr().err


def test_a_pause_takes_a_lease_and_a_bad_one_names_the_expected_form(api, tmp_path, capsys):
    from executive.cli.main import main
    server, client, tree = api
    assert client.pause(for_s=10).accepted and tree.seen[-1].for_s == 10.0
    assert client.request(tree.seen[-1].id)["for_s"] == 10.0
    assert client.pause().accepted and tree.seen[-1].for_s is None  # an operator's: held until resumed
    status, data = _raw(server.url, "POST", "/api/v1/pause", b'{"for_s": 900}', {"Authorization": f"Bearer {TOKEN}"})
    assert status == 400 and json.loads(data)["error"] == (
        "for_s: must be the pause's lease in seconds, a number from 1 to 600 (it resumes by itself then, unless "
        "paused again), or absent (held until resumed), not 900")
    token = tmp_path / "token"
    token.write_text(TOKEN + "\n")
    common = ["--api", server.url, "--api-token", str(token)]
    assert main(["pause", "--for", "30", *common]) == 0 and tree.seen[-1].for_s == 30.0
    seen = len(tree.seen)
    assert main(["pause", "--for", "0.5", *common]) == 2  # checked here, never sent
    assert "bt-exec: --for: must be the pause's lease in seconds, a number from 1 to 600" in capsys.readouterr().err
    assert len(tree.seen) == seen


def test_a_pause_and_a_resume_name_their_holder_and_a_resume_may_end_every_hold(api, tmp_path):
    from executive.cli.main import main
    server, client, tree = api
    assert client.pause(for_s=10, holder="fleet").accepted and tree.seen[-1].holder == "fleet"
    assert client.request(tree.seen[-1].id)["holder"] == "fleet"
    assert client.resume(holder="fleet").accepted and tree.seen[-1].holder == "fleet"
    assert not tree.seen[-1].all_holds
    assert client.resume().accepted and tree.seen[-1].holder is None  # the operator's
    token = tmp_path / "token"
    token.write_text(TOKEN + "\n")
    assert main(["resume", "--all", "--api", server.url, "--api-token", str(token)]) == 0
    assert tree.seen[-1].all_holds and tree.seen[-1].holder is None
    assert client.request(tree.seen[-1].id)["all"] is True
