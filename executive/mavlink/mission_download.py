"""The mission protocol's download, client side: MISSION_REQUEST_LIST, MISSION_COUNT, each item asked for."""

from __future__ import annotations

from typing import Any

from pymavlink.dialects.v20 import ardupilotmega as mavlink

from executive.mavlink.mission_items import MissionItem
from executive.mavlink.mission_transfer import MissionTransfer, TransferKind, TransferResult, TransferStep


class MissionDownload(MissionTransfer):
    """MISSION_REQUEST_LIST → MISSION_COUNT → (MISSION_REQUEST_INT ↔ MISSION_ITEM_INT)* → MISSION_ACK."""

    kind = TransferKind.DOWNLOAD

    def _begin(self, now: float) -> None:
        self.started_at = now
        self.step = TransferStep.LIST
        self._arm_timer(now, self.timeouts.timeout_s, progressed=True)
        self._endpoint.add_handler(self)
        self._send_list()

    def _send_list(self) -> None:
        self._endpoint.send(self._endpoint.mav.mission_request_list_encode(
            self._endpoint.target_system, self._endpoint.target_component, self.mission_type))

    def _request(self, seq: int) -> None:
        self._endpoint.send(self._endpoint.mav.mission_request_int_encode(
            self._endpoint.target_system, self._endpoint.target_component, seq, self.mission_type))

    def _current_timeout(self) -> float:
        return self.timeouts.timeout_s if self.step is TransferStep.LIST else self.timeouts.item_timeout_s

    def _resend(self) -> None:
        if self.step is TransferStep.LIST:
            self._send_list()
        else:
            self._request(len(self.items))

    def on_message(self, msg: Any, now: float) -> None:
        kind = msg.get_type()
        if kind not in ("MISSION_COUNT", "MISSION_ITEM_INT", "MISSION_ITEM", "MISSION_ACK") \
                or not self._for_us(msg):
            return
        with self._lock:
            if self.finished:
                return
            if kind == "MISSION_ACK":
                if msg.type == mavlink.MAV_MISSION_ERROR and self.step is TransferStep.LIST:
                    # Before any MISSION_COUNT a generic ERROR is most likely the answer to the end of the last
                    # upload (ArduCopter acks an item that comes after it ended with ERROR): not ours to end on.
                    # MISSION_REQUEST_LIST is sent again on timeout; an autopilot that refuses it for good says
                    # so again, and the retries end it.
                    return
                if msg.type != mavlink.MAV_MISSION_ACCEPTED:
                    self._finish(TransferResult.from_mav(msg.type), now)
                return
            if kind == "MISSION_COUNT":
                if self.step is not TransferStep.LIST:
                    return  # a duplicate answer to our MISSION_REQUEST_LIST
                self.total = msg.count
                if self.total == 0:
                    self._send_ack(mavlink.MAV_MISSION_ACCEPTED)
                    self._finish(TransferResult.ACCEPTED, now)
                    return
                self.step = TransferStep.ITEMS
                self._arm_timer(now, self.timeouts.item_timeout_s, progressed=True)
                self._request(0)
                return
            if self.step is not TransferStep.ITEMS or msg.seq != len(self.items):
                return  # duplicate or out of order: the right one is asked for again on timeout
            self.items.append(MissionItem.from_message(msg))
            self.done_items = len(self.items)
            if self.done_items == self.total:
                self._send_ack(mavlink.MAV_MISSION_ACCEPTED)
                self._finish(TransferResult.ACCEPTED, now)
                return
            self._arm_timer(now, self.timeouts.item_timeout_s, progressed=True)
            self._request(self.done_items)
