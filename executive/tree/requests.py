"""Requests from outside the tree (the onboard API, executive.api): add PoIs, skip one, pause, resume, abort, set
an input. Each is answered once, ``accepted`` or ``refused`` with the reason, and logged.

The API never commands the vehicle. A request goes into the :class:`RequestInbox` from the API's thread; the
runner takes new ones before each tick (:class:`RequestDesk`): an input it sets itself (the tree declared it,
with its type and range, executive.tree.loader.inputs); a change of the mission it puts on the blackboard
(``requests``) for the leaf that changes missions (LeafRole.CHANGES) to carry out or refuse. While an emergency
is in charge, or when no such leaf is running (after the last PoI, a tree without one), the runner refuses it at
once, so a refused request changes nothing and emergencies keep their priority. Before take-off, PoIs added or
skipped between the stages that take them (LeafRole.GROUND_CHANGES: ChangeOnGround) wait for the next one ahead.
"""

from __future__ import annotations

import enum
import itertools
import logging
import threading
from collections import deque
from collections.abc import Mapping
from dataclasses import dataclass, field
from typing import Any

import py_trees

from executive.mission.types import EndAction, Poi
from executive.schema.clock import wall
from executive.schema.ports import Port, PortError

log = logging.getLogger("bt_exec.changes")

MAX_PENDING = 16  # requests waiting for the tree at once; more are refused (a client that floods)


class RequestKind(enum.StrEnum):
    ADD_POIS = "add_pois"
    SKIP = "skip"
    PAUSE = "pause"
    RESUME = "resume"
    ABORT = "abort"
    SET_INPUT = "set_input"


class Verdict(enum.StrEnum):
    PENDING = "pending"
    ACCEPTED = "accepted"
    REFUSED = "refused"


@dataclass(eq=False)
class ChangeRequest:
    """One request, answered once (``accept``/``refuse``, from whichever thread decides); ``wait`` for it."""

    id: int
    kind: RequestKind
    pois: tuple[Poi, ...] = ()  # ADD_POIS
    ordered: bool = False  # ADD_POIS: flown in this order, one after the other (a survey's transects)
    poi: int | None = None  # SKIP: the PoI's number (as the summary numbers them; added ones after the file's)
    action: EndAction | None = None  # ABORT
    for_s: float | None = None  # PAUSE: its lease, seconds; it resumes by itself unless paused again (renewed)
    holder: str | None = None  # PAUSE, RESUME: whose hold (executive.mission.pause_holds); None: the operator's
    all_holds: bool = False  # RESUME: every holder's hold ends, not only its own
    held_by: tuple[str, ...] = ()  # RESUME accepted: the holds left (still paused), set by the leaf that took it
    name: str | None = None  # SET_INPUT
    value: Any = None
    source: str = ""  # who asked (the API client's address)
    received: float = field(default_factory=wall)
    verdict: Verdict = Verdict.PENDING
    reason: str = ""
    answered: float | None = None
    _done: threading.Event = field(default_factory=threading.Event, repr=False)
    _lock: threading.Lock = field(default_factory=threading.Lock, repr=False)

    def describe(self) -> str:
        if self.kind is RequestKind.ADD_POIS:
            return f"add {len(self.pois)} PoI{'s' if len(self.pois) != 1 else ''}" + (" in order" if self.ordered
                                                                                    else "")
        if self.kind is RequestKind.SKIP:
            return f"skip PoI {self.poi}"
        if self.kind is RequestKind.ABORT:
            return f"abort ({self.action})"
        if self.kind is RequestKind.SET_INPUT:
            return f"set input {self.name} = {self.value!r}"
        by = f" by {self.holder}" if self.holder else ""
        if self.kind is RequestKind.PAUSE and self.for_s is not None:
            return f"pause for {self.for_s:g} s{by}"
        if self.kind is RequestKind.RESUME and self.all_holds:
            return f"resume every hold{by}"
        return f"{self.kind}{by}"


    def _answer(self, verdict: Verdict, reason: str) -> bool:
        with self._lock:
            if self.verdict is not Verdict.PENDING:
                return False
            self.verdict, self.reason, self.answered = verdict, reason, wall()
        level = logging.INFO if verdict is Verdict.ACCEPTED else logging.WARNING
        log.log(level, "request %d (%s, from %s) %s%s", self.id, self.describe(), self.source or "?", verdict,
                f": {reason}" if reason else "")
        self._done.set()
        return True

    def accept(self, reason: str = "") -> bool:
        return self._answer(Verdict.ACCEPTED, reason)

    def refuse(self, reason: str) -> bool:
        return self._answer(Verdict.REFUSED, reason)

    @property
    def pending(self) -> bool:
        return self.verdict is Verdict.PENDING

    def wait(self, timeout_s: float) -> bool:
        """True once answered (within ``timeout_s``)."""
        return self._done.wait(timeout_s)

    def as_json(self) -> dict[str, Any]:
        out: dict[str, Any] = {"id": self.id, "kind": str(self.kind), "verdict": str(self.verdict),
                               "reason": self.reason, "received": round(self.received, 3),
                               "answered": round(self.answered, 3) if self.answered else None}
        if self.pois:
            out["pois"] = [{"lat": p.lat, "lon": p.lon, "alt": p.alt, "hold_s": p.hold_s, "photo": p.photo,
                            "name": p.name} for p in self.pois]
        for key in ("poi", "action", "name", "value", "for_s", "holder"):
            if getattr(self, key) is not None:
                out[key] = getattr(self, key)
        if self.all_holds:
            out["all"] = True
        if self.held_by:
            out["held_by"] = list(self.held_by)
        return out


class RequestInbox:
    """Where the API's thread leaves requests for the runner (thread-safe); the last ones, for GET /requests."""

    def __init__(self, max_pending: int = MAX_PENDING) -> None:
        self._lock = threading.Lock()
        self._new: list[ChangeRequest] = []
        self._ids = itertools.count(1)
        self.recent: deque[ChangeRequest] = deque(maxlen=100)
        self.max_pending = max_pending
        self.on_new: Any = None  # called (from the API's thread) after a submit: the runner's wake

    def submit(self, kind: RequestKind, source: str = "", **fields: Any) -> ChangeRequest:
        with self._lock:
            req = ChangeRequest(next(self._ids), kind, source=source, **fields)
            self.recent.append(req)
            waiting = sum(1 for r in self.recent if r.pending) - 1
        if waiting >= self.max_pending:
            req.refuse(f"{waiting} requests are waiting for the tree already (at most {self.max_pending})")
            return req
        log.info("request %d (%s) from %s", req.id, req.describe(), source or "?")
        with self._lock:
            self._new.append(req)
        if self.on_new is not None:
            self.on_new()
        return req

    def take(self) -> list[ChangeRequest]:
        with self._lock:
            new, self._new = self._new, []
        return new

    def find(self, request_id: int) -> ChangeRequest | None:
        with self._lock:
            return next((r for r in self.recent if r.id == request_id), None)


def changes_leaves(root: py_trees.behaviour.Behaviour) -> list[py_trees.behaviour.Behaviour]:
    """The leaves of the tree that carry out changes of the mission (their class declares LeafRole.CHANGES)."""
    from executive.tree.registry import LeafRole
    return [n for n in root.iterate()
            if {LeafRole.CHANGES, LeafRole.GROUND_CHANGES} & set(getattr(type(n), "roles", ()))]


class RequestDesk:
    """The runner's side: before each tick, new requests are answered, applied or handed to the tree; after it,
    those no running leaf can take are refused."""

    def __init__(self, inbox: RequestInbox, root: py_trees.behaviour.Behaviour, inputs: Mapping[str, Port],
                 write: Any, read: Any) -> None:
        self.inbox = inbox
        self._inputs = dict(inputs)
        self._write, self._read = write, read  # the blackboard's (executive.tree.blackboard.write/read)
        self._takers = changes_leaves(root)
        self._pending: list[ChangeRequest] = []

    def prepare(self) -> None:
        for name, port in self._inputs.items():
            self._write(name, port.default)
        self._write("requests", ())

    def before_tick(self) -> None:
        for req in self.inbox.take():
            if req.kind is RequestKind.SET_INPUT:
                self._set_input(req)
                continue
            fired = self._read("emergency") or ()
            if fired:
                detail = (self._read("emergency_detail") or {}).get(fired[0], "")
                req.refuse(f"emergency {fired[0]} is in charge" + (f" ({detail})" if detail else ""))
            elif not self._takers:
                req.refuse("this tree has no leaf that changes the mission in flight (role changes, e.g. "
                           "ChangeMission)")
            else:
                self._pending.append(req)
        self._pending = [r for r in self._pending if r.pending]
        self._write("requests", tuple(self._pending))

    def after_tick(self, tip: str) -> None:
        """Refuse what waits if no leaf that takes it is running (the mission is not being flown)."""
        if any(n.status == py_trees.common.Status.RUNNING for n in self._takers):
            return
        # Before take-off, between the stages that take them: PoIs added or skipped wait for the next
        # ChangeOnGround ahead (one not yet run), unless an emergency is in charge.
        ahead = not self._read("emergency") and any(getattr(n, "has_run", True) is False for n in self._takers)
        held = []
        for req in self._pending:
            if ahead and req.kind in (RequestKind.ADD_POIS, RequestKind.SKIP):
                held.append(req)
                continue
            req.refuse(f"the mission is not being flown now ({tip})")
        self._pending = held

    @property
    def aborted(self) -> ChangeRequest | None:
        """The abort the tree accepted, if one was."""
        return next((r for r in self.inbox.recent if r.kind is RequestKind.ABORT and r.verdict is Verdict.ACCEPTED),
                    None)

    def close(self, why: str) -> None:
        for req in self._pending + self.inbox.take():
            req.refuse(why)
        self._pending = []

    def _set_input(self, req: ChangeRequest) -> None:
        port = self._inputs.get(req.name or "")
        if port is None:
            names = ", ".join(sorted(self._inputs)) or "none"
            req.refuse(f"the tree declares no input {req.name!r} (its inputs: {names})")
            return
        try:
            value = port.check(req.value)
        except PortError as exc:
            req.refuse(str(exc))
            return
        self._write(port.name, value)
        req.accept()
