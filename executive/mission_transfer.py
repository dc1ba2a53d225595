"""The MAVLink mission protocol, client side: upload and download.

Each transfer is a small state machine driven by the link's reader thread, so
a MISSION_REQUEST_INT is answered the moment it arrives, whatever the tick
rate. Timeouts and retries follow the protocol's defaults (1500 ms, 250 ms
per item, 5 retries); the retry counter restarts whenever the transfer makes
progress. Duplicate and out-of-order requests are served, not errors, and so
is ArduPilot's MISSION_ACK(INVALID_SEQUENCE) for an item it already had.

``outcome`` is None while the transfer runs, then one of ``"accepted"``,
``"timeout"``, ``"cancelled"``, ``"incomplete"`` (an ACCEPTED ack before every
item was asked for), or the autopilot's MAV_MISSION_RESULT in lower case
without its prefix (``"no_space"``, ``"invalid_sequence"``, ``"denied"``, …).
"""

from __future__ import annotations

import logging
import threading
from dataclasses import dataclass

import executive  # noqa: F401
from pymavlink import mavutil

from executive.mission_items import MissionItem

mavlink = mavutil.mavlink
log = logging.getLogger("bt_exec.mission")


@dataclass(frozen=True)
class TransferTimeouts:
    timeout_s: float = 1.5
    item_timeout_s: float = 0.25
    retries: int = 5
    # Answer a legacy MISSION_REQUEST with a legacy MISSION_ITEM (float degrees,
    # ~1 m off at these latitudes). Off by default: ArduPilot asks with
    # MISSION_REQUEST but takes MISSION_ITEM_INT, as QGroundControl sends it.
    legacy_items: bool = False


def mission_result_name(result: int) -> str:
    entry = mavlink.enums["MAV_MISSION_RESULT"].get(result)
    if entry is None:
        return f"result_{result}"
    return entry.name.replace("MAV_MISSION_", "").lower()


class MissionTransfer:
    """Common state: outcome, progress, timing, retries, cancellation."""

    kind = "transfer"

    def __init__(self, link, mission_type: int = mavlink.MAV_MISSION_TYPE_MISSION,
                 timeouts: TransferTimeouts = TransferTimeouts()):
        self._link = link
        self.mission_type = mission_type
        self.timeouts = timeouts
        self.outcome: str | None = None
        self.total = 0
        self.done_items = 0
        self.started_at: float | None = None
        self.ended_at: float | None = None
        self.finished = False
        self.step = "idle"
        self._deadline = 0.0
        self._retries_left = timeouts.retries
        self._lock = threading.Lock()

    @property
    def ok(self) -> bool:
        return self.outcome == "accepted"

    @property
    def seconds(self) -> float | None:
        if self.started_at is None or self.ended_at is None:
            return None
        return self.ended_at - self.started_at

    def cancel(self, now: float) -> None:
        """Stop the transfer; tell the autopilot so it does not wait for us."""
        with self._lock:
            if self.finished:
                return
            self._finish("cancelled", now)
        self._send_ack(mavlink.MAV_MISSION_OPERATION_CANCELLED)

    # -- for subclasses ----------------------------------------------------
    def _finish(self, outcome: str, now: float) -> None:
        self.outcome = outcome
        self.ended_at = now
        self.step = "done"
        self.finished = True
        self._link.notify()
        log.info("mission %s %s after %.2f s (%d/%d items)", self.kind, outcome,
                 now - (self.started_at or now), self.done_items, self.total)

    def _arm_timer(self, now: float, timeout_s: float, progressed: bool) -> None:
        self._deadline = now + timeout_s
        if progressed:
            self._retries_left = self.timeouts.retries

    def _send_ack(self, result: int) -> None:
        self._link.send(self._link.mav.mission_ack_encode(
            self._link.target_system, self._link.target_component, result, self.mission_type))

    def _for_us(self, msg) -> bool:
        # QGroundControl may be talking to the same autopilot over the same router.
        return getattr(msg, "mission_type", 0) == self.mission_type and self._link.addressed_to_us(msg)

    def on_timer(self, now: float) -> None:
        with self._lock:
            if self.finished or now < self._deadline:
                return
            if self._retries_left <= 0:
                self._finish("timeout", now)
                return
            self._retries_left -= 1
            self._deadline = now + self._current_timeout()
            log.debug("mission %s: timeout in step %s, retrying", self.kind, self.step)
            self._resend()

    def _current_timeout(self) -> float:
        raise NotImplementedError

    def _resend(self) -> None:
        raise NotImplementedError


class MissionUpload(MissionTransfer):
    """MISSION_COUNT → (MISSION_REQUEST_INT ↔ MISSION_ITEM_INT)* → MISSION_ACK."""

    kind = "upload"

    def __init__(self, link, items: list[MissionItem], **kw):
        super().__init__(link, **kw)
        self.items = list(items)
        self.total = len(self.items)
        self._highest = -1
        self.out_of_sequence_acks = 0
        self._last_sent: tuple[int, bool] | None = None  # (seq, legacy)

    def start(self, now: float) -> "MissionUpload":
        self.started_at = now
        self.step = "count"
        self._arm_timer(now, self.timeouts.timeout_s, progressed=True)
        self._link.add_handler(self)  # before sending: the answer may beat us back
        self._send_count()
        return self

    def _send_count(self) -> None:
        self._link.send(self._link.mav.mission_count_encode(
            self._link.target_system, self._link.target_component, self.total, self.mission_type))

    def _send_item(self, seq: int, legacy: bool) -> None:
        self._last_sent = (seq, legacy)
        self._link.send(self.items[seq].encode(
            self._link.mav, self._link.target_system, self._link.target_component, seq, legacy))

    @property
    def last_item_requested(self) -> bool:
        """The autopilot asked for the last item: only the final MISSION_ACK may be missing."""
        return self.total > 0 and self._highest >= self.total - 1

    def _current_timeout(self) -> float:
        if self._highest >= self.total - 1:
            return self.timeouts.timeout_s
        return self.timeouts.item_timeout_s if self._highest >= 0 else self.timeouts.timeout_s

    def _resend(self) -> None:
        if self._last_sent is None:
            self._send_count()
        else:
            self._send_item(*self._last_sent)

    def on_message(self, msg, now: float) -> None:
        kind = msg.get_type()
        if kind not in ("MISSION_REQUEST_INT", "MISSION_REQUEST", "MISSION_ACK") or not self._for_us(msg):
            return
        with self._lock:
            if self.finished:
                return
            if kind == "MISSION_ACK":
                if msg.type == mavlink.MAV_MISSION_INVALID_SEQUENCE:
                    # ArduPilot answers a resent (already received) item this way
                    # and keeps the upload open (MissionItemProtocol::handle_mission_item).
                    self.out_of_sequence_acks += 1
                    log.debug("mission upload: INVALID_SEQUENCE ack ignored; still waiting")
                elif msg.type != mavlink.MAV_MISSION_ACCEPTED:
                    self._finish(mission_result_name(msg.type), now)
                elif self._highest >= self.total - 1:
                    self.done_items = self.total
                    self._finish("accepted", now)
                else:
                    self._finish("incomplete", now)
                return
            seq = msg.seq
            if seq >= self.total:
                log.debug("mission upload: request for seq %d of %d ignored", seq, self.total)
                return
            progressed = seq > self._highest
            if progressed:
                self._highest = seq
                self.done_items = seq  # items before this one were delivered
                self.step = "items"
            self._arm_timer(now, self._current_timeout(), progressed)
            self._send_item(seq, legacy=(kind == "MISSION_REQUEST" and self.timeouts.legacy_items))


class MissionDownload(MissionTransfer):
    """MISSION_REQUEST_LIST → MISSION_COUNT → (MISSION_REQUEST_INT ↔ MISSION_ITEM_INT)* → MISSION_ACK."""

    kind = "download"

    def __init__(self, link, **kw):
        super().__init__(link, **kw)
        self.items: list[MissionItem] = []

    def start(self, now: float) -> "MissionDownload":
        self.started_at = now
        self.step = "list"
        self._arm_timer(now, self.timeouts.timeout_s, progressed=True)
        self._link.add_handler(self)
        self._send_list()
        return self

    def _send_list(self) -> None:
        self._link.send(self._link.mav.mission_request_list_encode(
            self._link.target_system, self._link.target_component, self.mission_type))

    def _request(self, seq: int) -> None:
        self._link.send(self._link.mav.mission_request_int_encode(
            self._link.target_system, self._link.target_component, seq, self.mission_type))

    def _current_timeout(self) -> float:
        return self.timeouts.timeout_s if self.step == "list" else self.timeouts.item_timeout_s

    def _resend(self) -> None:
        if self.step == "list":
            self._send_list()
        else:
            self._request(len(self.items))

    def on_message(self, msg, now: float) -> None:
        kind = msg.get_type()
        if kind not in ("MISSION_COUNT", "MISSION_ITEM_INT", "MISSION_ITEM", "MISSION_ACK") \
                or not self._for_us(msg):
            return
        with self._lock:
            if self.finished:
                return
            if kind == "MISSION_ACK":
                if msg.type != mavlink.MAV_MISSION_ACCEPTED:
                    self._finish(mission_result_name(msg.type), now)
                return
            if kind == "MISSION_COUNT":
                if self.step != "list":
                    return  # a duplicate answer to our MISSION_REQUEST_LIST
                self.total = msg.count
                if self.total == 0:
                    self._send_ack(mavlink.MAV_MISSION_ACCEPTED)
                    self._finish("accepted", now)
                    return
                self.step = "items"
                self._arm_timer(now, self.timeouts.item_timeout_s, progressed=True)
                self._request(0)
                return
            if self.step != "items" or msg.seq != len(self.items):
                return  # duplicate or out of order: the right one is asked for again on timeout
            self.items.append(MissionItem.from_message(msg))
            self.done_items = len(self.items)
            if self.done_items == self.total:
                self._send_ack(mavlink.MAV_MISSION_ACCEPTED)
                self._finish("accepted", now)
                return
            self._arm_timer(now, self.timeouts.item_timeout_s, progressed=True)
            self._request(self.done_items)
