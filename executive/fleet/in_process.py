"""A vehicle's onboard API called in this process: the state and the inbox the HTTP server serves
(executive.api.state.FlightState, executive.tree.requests.RequestInbox), with ApiClient's methods, no socket.

A fleet on the stepped clock (executive.campaign.stepped_fleet) hands each flight's ``serve`` one of these. The
coordinator's client reads the very document GET ``/api/v1/state`` sends (not turned into JSON and back), and a write is
checked as the server checks it (a bad field is a 400) and left in the inbox; its wait for the tree's verdict is
made of steps. Its executive killed, it raises ApiError as a dead server would; its API silent, each call waits
out its timeout and raises. It counts the calls, by route.
"""

from __future__ import annotations

import urllib.parse
from collections import Counter
from typing import Any

from executive.api.client import Answer, ApiError
from executive.api.fields import DEFAULT_WAIT_S, MAX_WAIT_S, BadField, parse_poi, pause_for, resume_fields
from executive.api.fields import holder as holder_of
from executive.fleet.scheduler import Actor, Scheduler
from executive.mission.types import END_ACTIONS, EndAction
from executive.schema.ports import PortError
from executive.tree.requests import RequestKind, Verdict

MAX_POIS_PER_REQUEST = 50  # executive.api.server's
STATUS = {Verdict.ACCEPTED: 200, Verdict.REFUSED: 409, Verdict.PENDING: 202}


class InProcessApi:
    """One executive's API in this process: served from its flight's start until it ends (or is killed)."""

    def __init__(self, name: str, scheduler: Scheduler) -> None:
        self.name, self.url = name, f"stepped:{name}"
        self.scheduler = scheduler
        self.actor: Actor | None = None  # its flight's
        self.state: Any = None  # FlightState, once its flight serves it
        self.inbox: Any = None
        self.silent_until = -1.0  # the clock's time its API answers again (api_silent)
        self.killed = False
        self.calls: Counter[str] = Counter()

    # -- the flight's side (Flight(serve=...)) -----------------------------------
    def serve(self, state: Any, inbox: Any) -> InProcessApi:
        self.state, self.inbox = state, inbox
        return self

    def stop(self) -> None:
        self.state = self.inbox = None

    def alive(self) -> bool:
        """Whether its executive still runs (as a process would)."""
        return self.actor is not None and not self.actor.finished and not self.killed

    def client(self, timeout_s: float = 5.0) -> InProcessClient:
        return InProcessClient(self, timeout_s)

    # -- a call --------------------------------------------------------------
    def answering(self, route: str, timeout_s: float) -> Any:
        """The state, once the API answers this call; raises ApiError as an HTTP client would."""
        self.calls[route] += 1
        if self.killed or self.state is None:
            raise ApiError(f"no onboard API at {self.url}: [Errno 111] Connection refused "
                           f"(is bt-exec running with --api?)")
        if self.scheduler.clock.now < self.silent_until:
            self.scheduler.sleep(timeout_s)
            raise ApiError(f"no onboard API at {self.url}: timed out (is bt-exec running with --api?)")
        return self.state


class InProcessClient:
    """ApiClient's methods (executive.api.client) on an :class:`InProcessApi`."""

    def __init__(self, api: InProcessApi, timeout_s: float) -> None:
        self.api, self.url, self.timeout_s = api, api.url, timeout_s

    # -- reads ---------------------------------------------------------------
    def _document(self, route: str) -> Any:
        state = self.api.answering(route, self.timeout_s)
        with self.api.scheduler.held_by(self.api.actor):
            return state.document()

    def state(self) -> Any:
        return self._document("state")

    def telemetry(self) -> Any:
        return self._document("telemetry")["telemetry"]

    def mission(self) -> Any:
        return self._document("mission")["progress"]

    def tree(self) -> Any:
        return self._document("tree")["tree"]

    def requests(self) -> Any:
        self.api.answering("requests", self.timeout_s)
        return [r.as_json() for r in list(self.api.inbox.recent)]

    def request(self, request_id: int) -> Any:
        self.api.answering("requests", self.timeout_s)
        req = self.api.inbox.find(request_id)
        if req is None:
            raise ApiError(f"GET requests/{request_id}: 404 no request {request_id}", 404)
        return req.as_json()

    # -- writes --------------------------------------------------------------
    def add_pois(self, pois: list[dict[str, Any]], wait_s: float | None = None, ordered: bool = False) -> Answer:
        if not isinstance(pois, list) or not pois:
            return self._bad("POST", "pois", "pois", "must be a non-empty list of {lat, lon, alt, hold_s, photo, name}")
        if len(pois) > MAX_POIS_PER_REQUEST:
            return self._bad("POST", "pois", "pois", f"at most {MAX_POIS_PER_REQUEST} PoIs in one request, not "
                                                     f"{len(pois)}")
        try:
            parsed = tuple(parse_poi(p, f"pois[{i}].") for i, p in enumerate(pois))
        except BadField as exc:
            return self._bad("POST", "pois", exc.field, str(exc))
        return self._submit("POST", "pois", RequestKind.ADD_POIS, wait_s, pois=parsed, ordered=ordered)

    def add_poi(self, lat: float, lon: float, alt: float | None = None, hold_s: float | None = None,
                photo: bool | None = None, name: str | None = None, wait_s: float | None = None) -> Answer:
        poi = {k: v for k, v in dict(lat=lat, lon=lon, alt=alt, hold_s=hold_s, photo=photo, name=name).items()
               if v is not None}
        return self.add_pois([poi], wait_s)

    def skip(self, poi: int, wait_s: float | None = None) -> Answer:
        return self._submit("POST", f"pois/{poi}/skip", RequestKind.SKIP, wait_s, poi=poi)

    def pause(self, wait_s: float | None = None, for_s: float | None = None, holder: str | None = None) -> Answer:
        body = {k: v for k, v in (("for_s", for_s), ("holder", holder)) if v is not None}
        try:
            lease, by = pause_for(body), holder_of(body)
        except BadField as exc:
            return self._bad("POST", "pause", exc.field, str(exc))
        return self._submit("POST", "pause", RequestKind.PAUSE, wait_s, for_s=lease, holder=by)

    def resume(self, wait_s: float | None = None, holder: str | None = None, every: bool = False) -> Answer:
        try:
            fields = resume_fields({"holder": holder, "all": every})
        except BadField as exc:
            return self._bad("POST", "resume", exc.field, str(exc))
        return self._submit("POST", "resume", RequestKind.RESUME, wait_s, **fields)

    def abort(self, action: str = "rtl", wait_s: float | None = None) -> Answer:
        if action not in END_ACTIONS:
            return self._bad("POST", "abort", "action", f"must be 'rtl' or 'land', not {action!r}")
        return self._submit("POST", "abort", RequestKind.ABORT, wait_s, action=EndAction(action))

    def set_input(self, name: str, value: Any, wait_s: float | None = None) -> Answer:
        path = f"inputs/{urllib.parse.quote(name)}"
        state = self.api.answering(path, self.timeout_s)
        port = state.inputs.get(name)
        if port is None:
            return self._bad("PUT", path, "name", f"the tree declares no input {name!r} (its inputs: "
                                                  f"{', '.join(sorted(state.inputs)) or 'none'})")
        try:
            port.check(value)
        except PortError as exc:
            return self._bad("PUT", path, "value", str(exc))
        return self._submit("PUT", path, RequestKind.SET_INPUT, wait_s, counted=True, name=name, value=value)

    # -- the inbox -------------------------------------------------------------
    def _submit(self, method: str, path: str, kind: RequestKind, wait_s: float | None, counted: bool = False,
                **fields: Any) -> Answer:
        if not counted:
            self.api.answering(path, self.timeout_s)
        wait = DEFAULT_WAIT_S if wait_s is None else min(max(0.0, wait_s), MAX_WAIT_S)
        with self.api.scheduler.held_by(self.api.actor):
            req = self.api.inbox.submit(kind, source="coordinator", **fields)
        self.api.scheduler.until(lambda: not req.pending or self.api.killed, wait)
        if self.api.killed:
            raise ApiError(f"no HTTP answer from {self.url}: Remote end closed connection without response")
        body = req.as_json()
        return Answer(STATUS[req.verdict], str(req.verdict), req.reason, body)

    def _bad(self, method: str, path: str, field: str, message: str) -> Answer:
        raise ApiError(f"{method} {path}: 400 {field}: {message}", 400, {"error": message, "field": field})
