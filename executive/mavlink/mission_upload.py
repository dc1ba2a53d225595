"""The mission protocol's upload, client side: MISSION_COUNT, each item as it is asked for, the final ack."""

from __future__ import annotations

from typing import Any

from pymavlink.dialects.v20 import ardupilotmega as mavlink

from executive.mavlink.endpoint import Endpoint
from executive.mavlink.mission_items import MissionItem
from executive.mavlink.mission_transfer import (
    MissionTransfer,
    TransferKind,
    TransferResult,
    TransferStep,
    check_upload,
    log,
)
from executive.mavlink.names import command_name


class MissionUpload(MissionTransfer):
    """MISSION_COUNT → (MISSION_REQUEST_INT ↔ MISSION_ITEM_INT)* → MISSION_ACK."""

    kind = TransferKind.UPLOAD

    def __init__(self, endpoint: Endpoint, items: list[MissionItem], **kw: Any) -> None:
        super().__init__(endpoint, **kw)
        self.items = list(items)
        self.total = len(self.items)
        self._highest = -1
        self.out_of_sequence_acks = 0
        self._last_sent: tuple[int, bool] | None = None  # (seq, legacy)
        self._last_item_sends = 0  # how often the final item went: twice when a request or an ack was lost
        self.refused_seq: int | None = None  # the item the autopilot's refusal answered
        self._encoded: list[Any] = []  # MISSION_ITEM_INT of each item, made as the transfer begins

    def _begin(self, now: float) -> None:
        problem = check_upload(self.items, self.mission_type)
        self.started_at = now
        if problem is not None:
            self.detail = problem
            log.error("mission upload refused before sending: %s", problem)
            with self._lock:
                self._finish(TransferResult.INVALID_MISSION, now)
            return
        # Every item encoded before MISSION_COUNT goes: a request is answered with a message made already.
        ts, tc = self._endpoint.target_system or 0, self._endpoint.target_component or 0
        self._encoded = [item.encode(self._endpoint.mav, ts, tc, seq, False) for seq, item in enumerate(self.items)]
        self.step = TransferStep.COUNT
        self._arm_timer(now, self.timeouts.timeout_s, progressed=True)
        self._endpoint.add_handler(self)  # before sending: the answer may beat us back
        self._send_count()

    def _send_count(self) -> None:
        self._endpoint.send(self._endpoint.mav.mission_count_encode(
            self._endpoint.target_system, self._endpoint.target_component, self.total, self.mission_type))

    def _send_item(self, seq: int, legacy: bool) -> None:
        self._last_sent = (seq, legacy)
        if seq == self.total - 1:
            self._last_item_sends += 1
        if legacy:  # a legacy MISSION_ITEM, asked for with legacy_items only: made when asked
            ts, tc = self._endpoint.target_system or 0, self._endpoint.target_component or 0
            self._endpoint.send(self.items[seq].encode(self._endpoint.mav, ts, tc, seq, True))
        else:
            self._endpoint.send(self._encoded[seq])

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

    def on_message(self, msg: Any, now: float) -> None:
        kind = msg.get_type()
        if kind not in ("MISSION_REQUEST_INT", "MISSION_REQUEST", "MISSION_ACK") or not self._for_us(msg):
            return
        with self._lock:
            if self.finished:
                return
            if kind == "MISSION_ACK":
                if msg.type == mavlink.MAV_MISSION_INVALID_SEQUENCE:
                    # ArduPilot answers a resent (already received) item this way
                    # and keeps the upload open (MissionItemProtocol::handle_mission_item):
                    # its request for the next item was lost, and it asks again after 1 s.
                    # It is alive, so the resend that drew this costs no retry (up to stall_s).
                    self.out_of_sequence_acks += 1
                    self._retries_left = min(self.timeouts.retries, self._retries_left + 1)
                    log.debug("mission upload: INVALID_SEQUENCE ack ignored; still waiting")
                elif msg.type == mavlink.MAV_MISSION_ERROR and self.last_item_requested \
                        and self._last_item_sends > 1:
                    # ArduCopter answers an item with no upload open with MISSION_ERROR: the last item
                    # went again (resent, or asked for twice) and its ACCEPTED was lost. The read-back tells.
                    self.detail = "the final MISSION_ACK was lost (the autopilot had closed the upload)"
                    self._finish(TransferResult.TIMEOUT, now)
                elif msg.type != mavlink.MAV_MISSION_ACCEPTED:
                    if self._last_sent is not None:  # a refusal answers the item just sent
                        seq = self._last_sent[0]
                        self.refused_seq = seq
                        self.detail = (f"refused at item {seq} ({command_name(self.items[seq].command)}, "
                                       f"frame {self.items[seq].frame})")
                    self._finish(TransferResult.from_mav(msg.type), now)
                elif self._highest >= self.total - 1:
                    self.done_items = self.total
                    self._finish(TransferResult.ACCEPTED, now)
                else:
                    self._finish(TransferResult.INCOMPLETE, now)
                return
            seq = msg.seq
            if seq >= self.total:
                log.debug("mission upload: request for seq %d of %d ignored", seq, self.total)
                return
            progressed = seq > self._highest
            if progressed:
                self._highest = seq
                self.done_items = seq  # items before this one were delivered
                self.step = TransferStep.ITEMS
            self._arm_timer(now, self._current_timeout(), progressed)
            self._send_item(seq, legacy=(kind == "MISSION_REQUEST" and self.timeouts.legacy_items))
