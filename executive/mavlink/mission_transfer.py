"""The MAVLink mission protocol, client side: upload and download.

Each transfer is a small state machine driven by the link's reader thread, so
a MISSION_REQUEST_INT is answered the moment it arrives, whatever the tick
rate. Timeouts and retries follow the protocol's defaults (:class:`TransferTimeouts`);
the retry counter restarts whenever the transfer makes
progress, a resend the autopilot answers costs none, and no transfer goes
longer than ``stall_s`` without progress. Duplicate and out-of-order requests are served, not errors, and so
is ArduPilot's MISSION_ACK(INVALID_SEQUENCE) for an item it already had.

``outcome`` is None while the transfer runs, then a :class:`TransferResult`:
the autopilot's MAV_MISSION_RESULT (``NO_SPACE``, ``INVALID_SEQUENCE``,
``DENIED``, …) or the client's own (``TIMEOUT``, ``CANCELLED``,
``INCOMPLETE``: an ACCEPTED ack before every item was asked for,
``NOT_IN_CONTROL``, ``INVALID_MISSION``: refused before the first byte). Its
``value`` is the lower-case name that ``upload --json`` prints.

One transfer runs at a time on a link (:class:`TransferQueue`, as MAVSDK's
work queue): the mission protocol has one transfer per mission type in each
direction, and ArduPilot answers a second MISSION_COUNT during an upload with
a NACK.
"""

from __future__ import annotations

import enum
import logging
import threading
from collections import deque
from typing import Any, NamedTuple

from pymavlink.dialects.v20 import ardupilotmega as mavlink

from executive.mavlink.endpoint import Endpoint
from executive.mavlink.mission_items import MissionItem
from executive.mavlink.names import mission_result_name
from executive.schema.clock import monotonic
from executive.schema.ports import Port

log = logging.getLogger("bt_exec.mission")


class TransferTimeouts(NamedTuple):  # a named tuple: one compiled method at import, where a frozen dataclass has six
    """The mission protocol's defaults: 1500 ms for the first answer, 250 ms per item, 5 retries."""

    timeout_s: float = 1.5
    item_timeout_s: float = 0.25
    retries: int = 5
    # Answer a legacy MISSION_REQUEST with a legacy MISSION_ITEM (float degrees,
    # ~1 m off at these latitudes). Off by default: ArduPilot asks with
    # MISSION_REQUEST but takes MISSION_ITEM_INT, as QGroundControl sends it.
    legacy_items: bool = False


DEFAULT_TIMEOUTS = TransferTimeouts()
# The same three as ports: UploadMission's, and `bt-exec upload`'s options.
TIMEOUT_PORTS = (
    Port("timeout_s", float, DEFAULT_TIMEOUTS.timeout_s, "wait for the first request and the final ack",
         minimum=0.05, maximum=600),
    Port("item_timeout_s", float, DEFAULT_TIMEOUTS.item_timeout_s, "wait for each next request", minimum=0.01,
         maximum=600),
    Port("retries", int, DEFAULT_TIMEOUTS.retries, "resends before giving up", minimum=0, maximum=100),
)


class TransferKind(enum.StrEnum):
    """Which way a mission transfer goes (a handle's ``kind``; the log says it)."""

    UPLOAD = "upload"
    DOWNLOAD = "download"


class TransferResult(enum.StrEnum):
    """MAV_MISSION_RESULT, then the client's own outcomes."""

    ACCEPTED = "accepted"
    ERROR = "error"
    UNSUPPORTED_FRAME = "unsupported_frame"
    UNSUPPORTED = "unsupported"
    NO_SPACE = "no_space"
    INVALID = "invalid"
    INVALID_PARAM1 = "invalid_param1"
    INVALID_PARAM2 = "invalid_param2"
    INVALID_PARAM3 = "invalid_param3"
    INVALID_PARAM4 = "invalid_param4"
    INVALID_PARAM5_X = "invalid_param5_x"
    INVALID_PARAM6_Y = "invalid_param6_y"
    INVALID_PARAM7 = "invalid_param7"
    INVALID_SEQUENCE = "invalid_sequence"
    DENIED = "denied"
    OPERATION_CANCELLED = "operation_cancelled"
    TIMEOUT = "timeout"  # no answer after every retry
    CANCELLED = "cancelled"  # stopped by the executive
    INCOMPLETE = "incomplete"  # ACCEPTED before every item was asked for
    NOT_IN_CONTROL = "not_in_control"  # never sent: the executive relinquished control
    INVALID_MISSION = "invalid_mission"  # never sent: the items fail the pre-check
    INTERNAL_ERROR = "internal_error"  # the executive's own code failed on an answer (logged, in detail)

    @classmethod
    def from_mav(cls, result: int) -> TransferResult:
        try:
            return cls(mission_result_name(result).lower())
        except ValueError:
            log.warning("MISSION_ACK type %d is not a MAV_MISSION_RESULT this executive knows", result)
            return cls.ERROR


class TransferStep(enum.Enum):
    """Where a transfer is: waiting for its turn, for the first answer, in the items, or ended."""

    IDLE = "idle"  # queued behind another transfer, or not started
    COUNT = "count"  # upload: MISSION_COUNT sent, waiting for the first request
    LIST = "list"  # download: MISSION_REQUEST_LIST sent, waiting for MISSION_COUNT
    ITEMS = "items"  # items going one by one
    DONE = "done"


def check_upload(items: list[MissionItem], mission_type: int) -> str | None:
    """Why ``items`` must not be sent, or None: checked before MISSION_COUNT.

    Sequence numbers are the items' positions, so they are 0..n-1 by
    construction; what can still be wrong is more than one current item, or
    an item of another mission type (MISSION_ITEM_INT.mission_type must match
    MISSION_COUNT's).
    """
    if len(items) > 0xFFFF:
        return f"{len(items)} items: MISSION_COUNT holds at most 65535"
    current = [seq for seq, it in enumerate(items) if it.current]
    if len(current) > 1:
        return f"items {', '.join(map(str, current))} are all marked current; at most one may be"
    other = next((seq for seq, it in enumerate(items) if it.mission_type != mission_type), None)
    if other is not None:
        return (f"item {other} has mission_type {items[other].mission_type}, "
                f"the transfer is mission_type {mission_type}")
    return None


class RefusedTransfer:
    """Stands in for a transfer that was never started (no byte sent)."""

    finished = True
    ok = False
    seconds = None
    done_items = 0
    last_item_requested = False
    step = TransferStep.DONE

    def __init__(self, kind: TransferKind, outcome: TransferResult, items: list[MissionItem] | None = None,
                 detail: str = "") -> None:
        self.kind = kind
        self.outcome = outcome
        self.items = list(items or [])
        self.total = len(self.items)
        self.detail = detail

    def cancel(self, now: float | None = None) -> None:
        pass


class TransferQueue:
    """One mission transfer at a time per link; the next starts when the previous finishes."""

    def __init__(self) -> None:
        self._lock = threading.Lock()
        self._active: MissionTransfer | None = None
        self._waiting: deque[MissionTransfer] = deque()

    def submit(self, transfer: MissionTransfer, now: float) -> None:
        with self._lock:
            if self._active is not None and not self._active.finished:
                log.info("mission %s queued behind the %s under way", transfer.kind, self._active.kind)
                self._waiting.append(transfer)
                return
            self._active = transfer
        transfer._begin(now)

    def finished(self, transfer: MissionTransfer, now: float) -> None:
        """Called by a transfer as it ends (also a queued one, cancelled before it began)."""
        with self._lock:
            if transfer in self._waiting:
                self._waiting.remove(transfer)
                return
            if transfer is not self._active:
                return
            self._active = self._waiting.popleft() if self._waiting else None
            nxt = self._active
        if nxt is not None:
            nxt._begin(now)

    @property
    def busy(self) -> bool:
        with self._lock:
            return self._active is not None and not self._active.finished

    @property
    def under_way(self) -> bool:
        """``busy`` without the lock, for the reader's loop: a hint read every turn, never acted on alone."""
        active = self._active
        return active is not None and not active.finished


class MissionTransfer:
    """Common state: outcome, progress, timing, retries, cancellation."""

    kind: TransferKind  # each subclass's

    def __init__(self, endpoint: Endpoint, mission_type: int = mavlink.MAV_MISSION_TYPE_MISSION,
                 timeouts: TransferTimeouts = DEFAULT_TIMEOUTS, queue: TransferQueue | None = None) -> None:
        self._endpoint = endpoint
        self._queue = queue
        self.mission_type = mission_type
        self.timeouts = timeouts
        self.outcome: TransferResult | None = None
        self.detail = ""
        self.items: list[MissionItem] = []
        self.total = 0
        self.done_items = 0
        self.started_at: float | None = None
        self.ended_at: float | None = None
        self.finished = False
        self.step = TransferStep.IDLE
        self._deadline = 0.0
        self._retries_left = timeouts.retries
        self._progress_at = 0.0
        self._lock = threading.Lock()

    @property
    def ok(self) -> bool:
        return self.outcome is TransferResult.ACCEPTED

    @property
    def seconds(self) -> float | None:
        if self.started_at is None or self.ended_at is None:
            return None
        return self.ended_at - self.started_at

    @property
    def last_item_requested(self) -> bool:
        return False

    def start(self, now: float) -> MissionTransfer:
        """Begin, or with a queue, queue it: it begins at once unless another is under way."""
        if self._queue is None:
            self._begin(now)
        else:
            self._queue.submit(self, now)
        return self

    def cancel(self, now: float | None = None) -> None:
        """Stop the transfer; tell the autopilot so it does not wait for us."""
        now = monotonic() if now is None else now
        with self._lock:
            if self.finished:
                return
            if self.started_at is not None:  # a queued transfer has sent nothing to cancel
                self._send_ack(mavlink.MAV_MISSION_OPERATION_CANCELLED)
            self._finish(TransferResult.CANCELLED, now)

    def abort(self, reason: str, now: float) -> None:
        """End the transfer after an error in the executive's own code; the autopilot is told it is over."""
        with self._lock:
            if self.finished:
                return
            self.detail = reason
            if self.started_at is not None:
                self._send_ack(mavlink.MAV_MISSION_OPERATION_CANCELLED)
            self._finish(TransferResult.INTERNAL_ERROR, now)

    # -- for subclasses ----------------------------------------------------
    def _begin(self, now: float) -> None:
        raise NotImplementedError

    def _finish(self, outcome: TransferResult, now: float) -> None:
        self.outcome = outcome
        self.ended_at = now
        self.step = TransferStep.DONE
        self.finished = True
        self._endpoint.notify()
        log.info("mission %s %s after %.2f s (%d/%d items)", self.kind, outcome,
                 now - (self.started_at or now), self.done_items, self.total)
        if self._queue is not None:
            self._queue.finished(self, now)

    def _arm_timer(self, now: float, timeout_s: float, progressed: bool) -> None:
        self._deadline = now + timeout_s
        if progressed:
            self._retries_left = self.timeouts.retries
            self._progress_at = now

    @property
    def stall_s(self) -> float:
        """The longest a transfer may go without progress, however alive the autopilot is."""
        return self.timeouts.timeout_s * (self.timeouts.retries + 1)

    def _send_ack(self, result: int) -> None:
        self._endpoint.send(self._endpoint.mav.mission_ack_encode(
            self._endpoint.target_system, self._endpoint.target_component, result, self.mission_type))

    def _for_us(self, msg: Any) -> bool:
        # QGroundControl may be talking to the same autopilot over the same router.
        return getattr(msg, "mission_type", 0) == self.mission_type and self._endpoint.addressed_to_us(msg)

    def on_timer(self, now: float) -> None:
        with self._lock:
            if self.finished or self.started_at is None or now < self._deadline:
                return
            if self._retries_left <= 0 or now - self._progress_at > self.stall_s:
                self._finish(TransferResult.TIMEOUT, now)
                return
            self._retries_left -= 1
            self._deadline = now + self._current_timeout()
            log.debug("mission %s: timeout in step %s, retrying", self.kind, self.step.value)
            self._resend()

    def _current_timeout(self) -> float:
        raise NotImplementedError

    def _resend(self) -> None:
        raise NotImplementedError
