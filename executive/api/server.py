"""The onboard API: HTTP + WebSocket with JSON, for the companion computer's other programs (a camera manager, a
detector, a radio bridge) and the live view. Served with aiohttp, in its own thread and event loop, so it never
delays a tick: the tick only hands it references (executive.api.state), and requests go to the runner's inbox
(executive.tree.requests), which leaves carry out. The API never commands the vehicle.

aiohttp, not starlette with uvicorn: one library that is both the HTTP and WebSocket server (and a client), in
C-accelerated wheels for the Pi's aarch64 and armv7, with no ASGI server beside it to configure or pin.

Routes (all JSON; ``/api/v1``): GET ``state``, ``telemetry``, ``mission``, ``tree``, ``inputs``,
``requests``, ``requests/{id}``; POST ``pois``, ``pois/{n}/skip``, ``pause`` (``for_s``: a lease), ``resume``,
``abort``; PUT ``inputs/{name}``; GET ``stream`` (a WebSocket). Writes need the token (``Authorization: Bearer
TOKEN``), and listening beyond loopback needs one for reads too; it is compared in constant time. A write's
answer waits up to ``wait_s`` (default 5 s, at most 30) for the tree's verdict: 200 accepted, 409 refused, 202
still pending (GET ``requests/{id}`` tells later). Bad JSON or a bad field: 400 naming it. A client over its rate: 429.

The live view (executive.api.page) is served at ``/``: the page and its script need no token (they hold no
data); what they read (``view``, ``track``, ``state``, the stream) is guarded as every read is. A replay
(``bt-exec view LOG``) serves the same page with ``recording`` and no write routes.
"""

from __future__ import annotations

import asyncio
import hmac
import json
import logging
import math
import ssl
from typing import Any

from aiohttp import WSMsgType, web

from executive.api import page
from executive.api.fields import (
    DEFAULT_WAIT_S,
    MAX_WAIT_S,
    POI_FIELDS,
    BadField,
    Bind,
    Bucket,
    holder,
    number,
    parse_poi,
    pause_for,
    resume_fields,
)
from executive.api.site import SiteThread, open_site
from executive.api.state import FlightState, diff
from executive.mission.types import END_ACTIONS, EndAction
from executive.schema.ports import PortError
from executive.tree.requests import ChangeRequest, RequestInbox, RequestKind, Verdict

log = logging.getLogger("bt_exec.api")

PREFIX = "/api/v1"
STREAM_MAX_HZ = 5.0  # the WebSocket sends changes at most this often
SEND_TIMEOUT_S = 5.0  # a stream that takes no message this long is closed
MAX_BODY = 64 * 1024
MAX_POIS_PER_REQUEST = 50
READS_PER_S, READ_BURST = 20.0, 40.0  # per client address
WRITES_PER_S, WRITE_BURST = 2.0, 10.0


class ApiServer(SiteThread):
    """The API in its own thread: ``start()`` returns once it listens (``url`` says where); ``stop()`` ends it."""

    thread_name = "onboard-api"
    what = "the onboard API"

    def __init__(self, state: FlightState, inbox: RequestInbox, bind: Bind, token: str | None = None,
                 recording: dict[str, Any] | None = None, tls: ssl.SSLContext | None = None) -> None:
        if not bind.loopback and token is None:
            raise ValueError("an API that listens beyond loopback needs a token (--api-token FILE)")
        super().__init__()
        self.state, self.inbox, self.bind, self.token = state, inbox, bind, token
        self.tls = tls  # executive.api.tls.server_context: HTTPS and WSS
        self.recording = recording  # a replayed flight (executive.api.recording): the page shows it, not a flight
        self._tree: dict[str, Any] | None = None
        self._drawing: asyncio.Future[dict[str, Any]] | None = None
        self._buckets: dict[tuple[str, bool], Bucket] = {}
        self._changed: asyncio.Event | None = None
        self._broadcaster: asyncio.Future[None] | None = None
        self._sockets: dict[web.WebSocketResponse, _Viewer] = {}  # each stream, and what it was sent last
        self.requests_served = 0
        self.internal_errors = 0

    # -- life cycle ----------------------------------------------------------
    def start(self, timeout_s: float = 10.0) -> str:
        url = super().start(timeout_s)
        self.state.listeners.append(self._wake)
        self.state.attach_logs()
        return url

    def stop(self) -> None:
        self.state.detach_logs()
        if self._wake in self.state.listeners:
            self.state.listeners.remove(self._wake)
        super().stop()

    def _wake(self) -> None:
        loop, changed = self._loop, self._changed
        if loop is not None and changed is not None and self._sockets:
            loop.call_soon_threadsafe(changed.set)

    def _closing(self, loop: asyncio.AbstractEventLoop) -> None:
        if self._broadcaster is not None:
            self._broadcaster.cancel()
            loop.run_until_complete(asyncio.gather(self._broadcaster, return_exceptions=True))
        for ws in list(self._sockets):
            loop.run_until_complete(ws.close())

    async def _listen(self, runner: web.AppRunner) -> None:
        self._changed = asyncio.Event()
        self._broadcaster = asyncio.ensure_future(self._broadcast())
        self.url = await open_site(runner, self.bind, self.tls)
        if self.bind.unix is None and self.tls is None and not self.bind.loopback:
            log.warning("onboard API on %s without TLS: its token crosses the network in clear, for anyone "
                        "listening on it to read (--api-cert CERT --api-key KEY serve it over HTTPS)", self.url)
        log.info("onboard API on %s (%s)", self.url, "token needed for writes" + (
            " and reads" if not self.bind.loopback else "") if self.token else "read-only: no token given")

    def _app(self) -> web.Application:
        app = web.Application(client_max_size=MAX_BODY, middlewares=[self._guard])
        r = app.router
        r.add_get("/", self._page)
        r.add_get("/view/{name}", self._asset)
        r.add_get(f"{PREFIX}/view", self._get_view)
        if self.recording is not None:
            r.add_get(f"{PREFIX}/recording", self._get_recording)
            return app
        r.add_get(f"{PREFIX}/track", self._get_track)
        r.add_get(f"{PREFIX}/state", self._get_state)
        r.add_get(f"{PREFIX}/telemetry", self._get_section("telemetry"))
        r.add_get(f"{PREFIX}/mission", self._get_section("progress"))
        r.add_get(f"{PREFIX}/tree", self._get_section("tree"))
        r.add_get(f"{PREFIX}/inputs", self._get_section("inputs"))
        r.add_get(f"{PREFIX}/requests", self._get_requests)
        r.add_get(f"{PREFIX}/requests/{{id}}", self._get_request)
        r.add_post(f"{PREFIX}/pois", self._post_pois)
        r.add_post(f"{PREFIX}/pois/{{n}}/skip", self._post_skip)
        r.add_post(f"{PREFIX}/pause", self._post_pause)
        r.add_post(f"{PREFIX}/resume", self._post_resume)
        r.add_post(f"{PREFIX}/abort", self._post_abort)
        r.add_put(f"{PREFIX}/inputs/{{name}}", self._put_input)
        r.add_get(f"{PREFIX}/stream", self._stream)
        return app

    # -- the guard: token, rate, and never a crash -----------------------------
    def _authorised(self, request: web.Request) -> bool:
        if self.token is None:
            return False
        given = request.headers.get("Authorization", "").removeprefix("Bearer ").strip()
        if not given and request.method == "GET" and request.path == f"{PREFIX}/stream":
            # A browser's WebSocket cannot send the header: ?token= on the stream only, as tokens in URLs end up
            # in logs (a proxy's, the shell's history); every other route needs the header.
            given = request.query.get("token", "")
        return hmac.compare_digest(given.encode(), self.token.encode())

    @web.middleware
    async def _guard(self, request: web.Request, handler: Any) -> web.StreamResponse:
        self.requests_served += 1
        write = request.method not in ("GET", "HEAD")
        client = request.remote or "unix"
        bucket = self._buckets.setdefault((client, write), Bucket(*(
            (WRITES_PER_S, WRITE_BURST) if write else (READS_PER_S, READ_BURST))))
        if len(self._buckets) > 1000:  # many addresses: forget the old ones
            self._buckets = {(client, write): bucket}
        if not bucket.take():
            return _error(429, "too many requests: slow down")
        guarded = request.path.startswith(PREFIX + "/")  # the page's own files hold no data
        if guarded and (write or not self.bind.loopback) and not self._authorised(request):
            if self.token is None:
                return _error(401, "this API is read-only: bt-exec was started without --api-token")
            return _error(401, "a valid token is needed (Authorization: Bearer TOKEN)")
        try:
            response: web.StreamResponse = await handler(request)
            return response
        except web.HTTPException as exc:
            return _error(exc.status, exc.reason)
        except BadField as exc:
            return _error(400, str(exc), field=exc.field)
        except Exception:  # a bug of ours: logged, answered, never the executive's end
            self.internal_errors += 1
            log.exception("internal error in the onboard API on %s %s", request.method, request.path)
            return _error(500, "internal error (logged)")

    # -- the live view -----------------------------------------------------------
    async def _page(self, request: web.Request) -> web.Response:
        return _compressed(web.Response(text=page.asset("index.html"), content_type="text/html",
                                        headers={"Cache-Control": "no-cache"}), request)

    async def _asset(self, request: web.Request) -> web.Response:
        name = request.match_info["name"]
        if name not in page.ASSETS:
            return _error(404, f"no {name}")
        return _compressed(web.Response(text=page.asset(name), content_type=page.ASSETS[name],
                                        headers={"Cache-Control": "no-cache"}), request)

    async def _get_view(self, request: web.Request) -> web.Response:
        """What the page needs before the stream: the tree's drawing, the fence, the thresholds, and whether
        this viewer may command (a write token given: the controls are shown)."""
        if self._tree is None:  # dot runs once, off the event loop, however many viewers ask at once
            if self._drawing is None:
                diagram = self.recording.get("diagram") if self.recording is not None else self.state.diagram
                self._drawing = asyncio.get_running_loop().run_in_executor(None, page.tree_drawing, diagram)
            self._tree = await self._drawing
        info = dict(self.recording["view"]) if self.recording is not None else self.state.view()
        info.update(mode="replay" if self.recording is not None else "live", tree=self._tree,
                    writes=self.recording is None and self.token is not None,
                    authorised=self.recording is None and self._authorised(request))
        return _compressed(web.json_response(info, dumps=_dumps), request)

    async def _get_recording(self, request: web.Request) -> web.Response:
        return _compressed(web.json_response(self.recording, dumps=_dumps), request)

    async def _get_track(self, request: web.Request) -> web.Response:
        try:
            after = float(request.query.get("after", "-1"))
        except ValueError:
            raise BadField("after", "must be seconds since the first tick") from None
        return _compressed(web.json_response(self.state.track_after(after), dumps=_dumps), request)

    # -- reads -----------------------------------------------------------------
    async def _get_state(self, request: web.Request) -> web.Response:
        return web.json_response(self.state.document(), dumps=_dumps)

    def _get_section(self, section: str) -> Any:
        async def get(request: web.Request) -> web.Response:
            return web.json_response(self.state.document()[section], dumps=_dumps)
        return get

    async def _get_requests(self, request: web.Request) -> web.Response:
        return web.json_response([r.as_json() for r in list(self.inbox.recent)], dumps=_dumps)

    async def _get_request(self, request: web.Request) -> web.Response:
        raw = request.match_info["id"]
        req = self.inbox.find(int(raw)) if raw.isdigit() else None
        if req is None:
            return _error(404, f"no request {raw}")
        return web.json_response(req.as_json(), dumps=_dumps)

    # -- writes ----------------------------------------------------------------
    async def _body(self, request: web.Request) -> dict[str, Any]:
        if not request.can_read_body:
            return {}
        try:
            body = json.loads(await request.text())
        except (ValueError, UnicodeDecodeError) as exc:
            raise BadField("body", f"not JSON: {exc}") from None
        if not isinstance(body, dict):
            raise BadField("body", "must be a JSON object")
        return body

    def _wait_s(self, body: dict[str, Any]) -> float:
        wait = number(body, "wait_s", "", 0, MAX_WAIT_S)
        return DEFAULT_WAIT_S if wait is None else wait

    async def _submit(self, request: web.Request, kind: RequestKind, wait_s: float, **fields: Any) -> web.Response:
        req = self.inbox.submit(kind, source=request.remote or "unix", **fields)
        await asyncio.get_running_loop().run_in_executor(None, req.wait, wait_s)
        return _verdict(req)

    async def _post_pois(self, request: web.Request) -> web.Response:
        body = await self._body(request)
        unknown = set(body) - {"pois", "wait_s", "ordered", *POI_FIELDS}
        if unknown:
            raise BadField(sorted(unknown)[0], "unknown field (give pois: [...] and ordered, or one PoI's fields, "
                                               "and wait_s)")
        wait = self._wait_s(body)
        ordered = body.get("ordered", False)
        if not isinstance(ordered, bool):
            raise BadField("ordered", f"must be true (fly them in this order, one after the other: a survey's "
                                      f"transects) or false, not {ordered!r}")
        if "pois" in body:
            raw = body["pois"]
            if not isinstance(raw, list) or not raw:
                raise BadField("pois", f"must be a non-empty list of {{{', '.join(POI_FIELDS)}}}")
            if len(raw) > MAX_POIS_PER_REQUEST:
                raise BadField("pois", f"at most {MAX_POIS_PER_REQUEST} PoIs in one request, not {len(raw)}")
            pois = tuple(parse_poi(p, f"pois[{i}].") for i, p in enumerate(raw))
        else:
            pois = (parse_poi({k: v for k, v in body.items() if k not in ("wait_s", "ordered")}),)
        return await self._submit(request, RequestKind.ADD_POIS, wait, pois=pois, ordered=ordered)

    async def _post_skip(self, request: web.Request) -> web.Response:
        raw = request.match_info["n"]
        if not raw.isdigit() or int(raw) < 1:
            raise BadField("n", f"must be a PoI number from 1, not {raw!r}")
        body = await self._body(request)
        return await self._submit(request, RequestKind.SKIP, self._wait_s(body), poi=int(raw))

    async def _post_pause(self, request: web.Request) -> web.Response:
        body = await self._body(request)
        return await self._submit(request, RequestKind.PAUSE, self._wait_s(body), for_s=pause_for(body),
                                  holder=holder(body))

    async def _post_resume(self, request: web.Request) -> web.Response:
        body = await self._body(request)
        return await self._submit(request, RequestKind.RESUME, self._wait_s(body), **resume_fields(body))

    async def _post_abort(self, request: web.Request) -> web.Response:
        body = await self._body(request)
        action = body.get("action", EndAction.RTL.value)
        if not isinstance(action, str) or action not in END_ACTIONS:
            raise BadField("action", f"must be 'rtl' or 'land', not {action!r}")
        return await self._submit(request, RequestKind.ABORT, self._wait_s(body), action=EndAction(action))

    async def _put_input(self, request: web.Request) -> web.Response:
        body = await self._body(request)
        if "value" not in body:
            raise BadField("value", "required")
        # Bad input is a 400 here, before the tree sees it, as a bad PoI field is (the tree checks it again).
        name, port = request.match_info["name"], self.state.inputs.get(request.match_info["name"])
        if port is None:
            raise BadField("name", f"the tree declares no input {name!r} (its inputs: "
                                   f"{', '.join(sorted(self.state.inputs)) or 'none'})")
        try:
            port.check(body["value"])
        except PortError as exc:
            raise BadField("value", str(exc)) from None
        return await self._submit(request, RequestKind.SET_INPUT, self._wait_s(body),
                                  name=request.match_info["name"], value=body["value"])

    # -- the stream ------------------------------------------------------------
    async def _stream(self, request: web.Request) -> web.WebSocketResponse:
        """The state and the events so far, then (from ``_broadcast``) what changed; the client says nothing."""
        ws = web.WebSocketResponse(heartbeat=10.0, max_msg_size=MAX_BODY)
        await ws.prepare(request)
        sent = self.state.document()
        backlog = self.state.events_after(0)  # a viewer that (re)connects gets the timeline so far
        viewer = self._sockets[ws] = _Viewer(sent, backlog[-1]["n"] if backlog else 0)
        try:
            await ws.send_str(_dumps({"type": "state", "state": sent}))
            if backlog:
                await ws.send_str(_dumps({"type": "events", "events": backlog}))
            viewer.ready = True
            assert self._changed is not None
            self._changed.set()  # what changed while it was being sent
            async for msg in ws:  # until it closes; what a client sends is not acted on
                if msg.type == WSMsgType.ERROR:
                    break
        finally:
            self._sockets.pop(ws, None)
        return ws

    async def _broadcast(self) -> None:
        """At most STREAM_MAX_HZ times a second, what changed since each stream's last message. Streams sent the
        same document (all of them, but one that just joined) share one diff and one JSON text, so three viewers
        cost the API thread little more than one; a stream that cannot take a message in SEND_TIMEOUT_S is closed
        (its viewer reconnects and is sent the whole state)."""
        assert self._changed is not None
        while True:
            await self._changed.wait()
            self._changed.clear()
            if not self._sockets:
                continue
            try:
                await self._round()
            except Exception:  # a bug of ours: logged, and the streams go on at the next change
                self.internal_errors += 1
                log.exception("internal error in the onboard API's stream")
            await asyncio.sleep(1.0 / STREAM_MAX_HZ)

    async def _round(self) -> None:
        """One message (or none) to each stream: what changed since what it was sent last."""
        doc = self.state.document()
        groups: dict[tuple[int, int], list[tuple[web.WebSocketResponse, _Viewer]]] = {}
        for ws, viewer in list(self._sockets.items()):
            if not viewer.ready:
                continue
            groups.setdefault((id(viewer.sent), viewer.events), []).append((ws, viewer))
        for (_, events), members in groups.items():
            texts = []
            new_events = self.state.events_after(events)
            if new_events:
                texts.append(_dumps({"type": "events", "events": new_events}))
            changed = diff(doc, members[0][1].sent)
            if changed:
                texts.append(_dumps({"type": "changes", "version": doc["version"], "changes": changed}))
            for _, viewer in members:
                viewer.sent, viewer.events = doc, new_events[-1]["n"] if new_events else events
            if texts:
                await asyncio.gather(*(self._send(ws, texts) for ws, _ in members))

    async def _send(self, ws: web.WebSocketResponse, texts: list[str]) -> None:
        try:
            for text in texts:
                await asyncio.wait_for(ws.send_str(text), SEND_TIMEOUT_S)
        except (TimeoutError, ConnectionError, RuntimeError):
            self._sockets.pop(ws, None)
            await ws.close()


class _Viewer:
    """A stream's last document sent and the number of its last event sent."""

    __slots__ = ("events", "ready", "sent")

    def __init__(self, sent: dict[str, Any], events: int) -> None:
        self.sent, self.events = sent, events
        self.ready = False  # its first messages are not sent yet


def _dumps(value: Any) -> str:
    return json.dumps(_clean(value), default=str)


def _clean(value: Any) -> Any:
    if isinstance(value, float) and not math.isfinite(value):
        return None
    if isinstance(value, dict):
        return {k: _clean(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [_clean(v) for v in value]
    return value


def _compressed(response: web.Response, request: web.Request) -> web.Response:
    if "gzip" in request.headers.get("Accept-Encoding", "") and len(response.body or b"") > 1024:  # type: ignore[arg-type]
        response.enable_compression()
    return response


def _error(status: int, message: str, **extra: Any) -> web.Response:
    return web.json_response({"error": message, **extra}, status=status)


def _verdict(req: ChangeRequest) -> web.Response:
    status = {Verdict.ACCEPTED: 200, Verdict.REFUSED: 409, Verdict.PENDING: 202}[req.verdict]
    return web.json_response(req.as_json(), status=status, dumps=_dumps)
