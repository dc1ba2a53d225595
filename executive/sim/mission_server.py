"""The autopilot's side of the MAVLink mission protocol.

Upload: MISSION_COUNT -> we ask MISSION_REQUEST(seq) for each item, as
ArduPilot does (again after our own 1 s timeout; an item out of sequence gets
MISSION_ACK(INVALID_SEQUENCE) and the upload stays open) -> MISSION_ACK. Download: MISSION_REQUEST_LIST ->
MISSION_COUNT, then we answer each MISSION_REQUEST(_INT). MISSION_CLEAR_ALL.
ArduPilot's rule: mission seq 0 is home; whatever is uploaded there is
replaced by home, which reads 0/0 until the vehicle has one. Items are kept
as ArduPilot keeps them (executive/sim/storage.py): what reads back is what
fitted, and a command ArduPilot does not know is refused with
MAV_MISSION_UNSUPPORTED, ending the upload.
"""

from __future__ import annotations

import random
from collections.abc import Callable
from typing import Any

from pymavlink.dialects.v20 import ardupilotmega as mavlink2

from executive.sim import storage
from executive.sim.items import Item
from executive.sim.vehicle_model import VehicleModel

REREQUEST_S = 1.0  # wall seconds before asking for an item again
REREQUEST_LIMIT = 8


class MissionServer:
    def __init__(self, send: Callable[[Any], bool], model: VehicleModel, capacity: int = 700,
                 rng: random.Random | None = None) -> None:
        self._send = send  # send(msg) -> bool
        self.model = model
        self.capacity = capacity
        self.rng = rng
        self.dup_p = 0.0
        self.disorder_p = 0.0
        self.legacy_requests = True
        self.home_slot = True  # ArduPilot's seq 0; PX4 has none
        # How a received item is kept: ArduPilot's AP_Mission (PX4's personality gives its own).
        self.store: Callable[[dict[str, Any], int, int], tuple[int, Item | None]] = storage.store
        self.store_fence_or_rally: Callable[[dict[str, Any], int, int], tuple[int, Item | None]] = \
            storage.store_fence_or_rally
        self.fence_problem: Callable[[list[Item]], int | None] = storage.fence_problem
        # The frame a stored item reads back in (MISSION_REQUEST_INT or not), and the rally points RTL flies to.
        self.read_frame: Callable[[int, bool], int] = lambda frame, as_int: frame
        self.rally_places: Callable[[list[Item]], list[tuple[float, float]]] = \
            lambda items: [(it.x / 1e7, it.y / 1e7) for it in items]
        self.pending_nack: list[int] = []
        self.stores: dict[int, list[Item]] = {0: [], 1: [], 2: []}
        self._rx: dict[str, Any] | None = None  # the upload under way
        self.uploads_accepted = 0

    # -- helpers ---------------------------------------------------------------
    def _ack(self, mav: Any, peer: tuple[int, int], result: int, mission_type: int) -> None:
        self._send(mav.mission_ack_encode(peer[0], peer[1], result, mission_type))

    def _request(self, mav: Any, now: float) -> None:
        # ArduPilot asks with the legacy MISSION_REQUEST (queued_request_send)
        # and takes either MISSION_ITEM or MISSION_ITEM_INT in answer.
        rx = self._rx
        assert rx is not None
        encode = mav.mission_request_encode if self.legacy_requests else mav.mission_request_int_encode
        if self.disorder_p and rx["next"] > 0 and self.rng is not None and self.rng.random() < self.disorder_p:
            # Out of order: an item already received asked for again first. The mission protocol lets the
            # receiver ask for any item until it has acked the whole (MISSION_REQUEST_INT's seq is its choice).
            again = self.rng.randrange(rx["next"])
            rx["again"].add(again)
            self._send(encode(rx["peer"][0], rx["peer"][1], again, rx["type"]))
        self._send(encode(rx["peer"][0], rx["peer"][1], rx["next"], rx["type"]))
        if self.dup_p and self.rng is not None and self.rng.random() < self.dup_p:
            self._send(encode(rx["peer"][0], rx["peer"][1], rx["next"], rx["type"]))
        rx["deadline"] = now + REREQUEST_S

    def home_item(self) -> Item:
        m = self.model
        lat, lon, alt = m.home or (0.0, 0.0, 0.0)  # AP_Mission: home reads 0/0 before it is set
        return Item(0, mavlink2.MAV_FRAME_GLOBAL, mavlink2.MAV_CMD_NAV_WAYPOINT, 0, 1, 0, 0, 0, 0,
                    round(lat * 1e7), round(lon * 1e7), alt)

    def _items(self, mission_type: int) -> list[Item]:
        if mission_type == 0:
            return self.model.mission
        return self.stores.setdefault(mission_type, [])

    # -- messages --------------------------------------------------------------
    def handle(self, msg: Any, mav: Any, now: float) -> None:
        kind = msg.get_type()
        peer = (msg.get_srcSystem(), msg.get_srcComponent())
        mtype = getattr(msg, "mission_type", 0)
        if kind == "MISSION_COUNT":
            self._on_count(msg, mav, peer, mtype, now)
        elif kind in ("MISSION_ITEM_INT", "MISSION_ITEM"):
            self._on_item(msg, mav, peer, mtype, now)
        elif kind == "MISSION_REQUEST_LIST":
            if self._rx is not None:
                self._ack(mav, peer, mavlink2.MAV_MISSION_DENIED, mtype)
                return
            items = self._items(mtype)
            self._send(mav.mission_count_encode(peer[0], peer[1], len(items), mtype))
        elif kind in ("MISSION_REQUEST_INT", "MISSION_REQUEST"):
            items = self._items(mtype)
            if msg.seq >= len(items):
                self._ack(mav, peer, mavlink2.MAV_MISSION_INVALID_SEQUENCE, mtype)
                return
            it = items[msg.seq]
            if mtype == 0 and msg.seq == 0 and self.home_slot:
                it = self.home_item()
            current = int(msg.seq == self.model.mission_seq)
            if kind == "MISSION_REQUEST_INT":
                self._send(mav.mission_item_int_encode(
                    peer[0], peer[1], msg.seq, self.read_frame(it.frame, True), it.command, current,
                    it.autocontinue, it.param1, it.param2, it.param3, it.param4, it.x, it.y, it.z, mtype))
            else:
                self._send(mav.mission_item_encode(
                    peer[0], peer[1], msg.seq, self.read_frame(it.frame, False), it.command, current,
                    it.autocontinue, it.param1, it.param2, it.param3, it.param4, it.x / 1e7, it.y / 1e7,
                    it.z, mtype))
        elif kind == "MISSION_CLEAR_ALL":
            if mtype == 0:
                self.model.mission = []
                self.model.mission_running = False
            else:
                self.stores[mtype] = []
            self._ack(mav, peer, mavlink2.MAV_MISSION_ACCEPTED, mtype)
        elif kind == "MISSION_ACK":
            if self._rx is not None and self._rx["type"] == mtype:
                self._rx = None  # the client gave up or cancelled
        elif kind == "MISSION_SET_CURRENT":
            self.model.set_current(msg.seq)

    def _on_count(self, msg: Any, mav: Any, peer: tuple[int, int], mtype: int, now: float) -> None:
        if self._rx is not None and self._rx["peer"] != peer:
            self._ack(mav, peer, mavlink2.MAV_MISSION_DENIED, mtype)  # ArduPilot: one uploader at a time
            return
        if self.pending_nack:
            self._rx = None
            self._ack(mav, peer, self.pending_nack.pop(0), mtype)
            return
        if mtype == 0 and msg.count > self.capacity:
            self._ack(mav, peer, mavlink2.MAV_MISSION_NO_SPACE, mtype)
            return
        if msg.count == 0:
            if mtype == 0:
                self.model.mission = []
            else:
                self.stores[mtype] = []
                if mtype == mavlink2.MAV_MISSION_TYPE_RALLY:
                    self.model.rally = []
            self._ack(mav, peer, mavlink2.MAV_MISSION_ACCEPTED, mtype)
            return
        self._rx = {"peer": peer, "type": mtype, "count": msg.count, "next": 0, "items": [],
                    "tries": 0, "deadline": now, "again": set()}
        self._request(mav, now)

    def _on_item(self, msg: Any, mav: Any, peer: tuple[int, int], mtype: int, now: float) -> None:
        rx = self._rx
        if rx is None:
            # ArduCopter 4.1 answers an item with no upload open (a resend after its final ACK was lost).
            self._ack(mav, peer, mavlink2.MAV_MISSION_ERROR, mtype)
            return
        if rx["type"] != mtype or peer != rx["peer"]:
            return
        if msg.seq in rx["again"] and msg.seq < rx["next"]:
            rx["again"].discard(msg.seq)  # the answer to an item asked for again: already kept
            return
        if msg.seq != rx["next"]:
            # As ArduPilot: say so, keep the upload open, ask again on our timeout.
            self._ack(mav, peer, mavlink2.MAV_MISSION_INVALID_SEQUENCE, mtype)
            return
        fields = msg.to_dict()
        if kind_is_legacy(msg) and msg.command not in (mavlink2.MAV_CMD_DO_DIGICAM_CONTROL,
                                                       mavlink2.MAV_CMD_DO_DIGICAM_CONFIGURE):
            # AP_Mission::mavlink_to_mission_cmd: x/y * 1e7 in float, except where they are not a position.
            fields["x"], fields["y"] = int(storage.float32(msg.x * 1e7)), int(storage.float32(msg.y * 1e7))
        result, item = (self.store(fields, msg.seq, mtype) if mtype == 0 else
                        self.store_fence_or_rally(fields, msg.seq, mtype))
        if result != mavlink2.MAV_MISSION_ACCEPTED:
            self._rx = None
            self._ack(mav, peer, result, mtype)
            return
        rx["items"].append(item)
        rx["next"] += 1
        rx["tries"] = 0
        if rx["next"] < rx["count"]:
            self._request(mav, now)
            return
        items = rx["items"]
        self._rx = None
        problem = self.fence_problem(items) if mtype == mavlink2.MAV_MISSION_TYPE_FENCE else None
        if problem is not None:  # the fence is checked whole, once every item is in
            self._ack(mav, peer, problem, mtype)
            return
        if mtype == 0:
            if self.home_slot:
                items[0] = self.home_item()
            flying_it = self.model.armed and self.model.mode == "AUTO" and self.model.mission_running
            self.model.mission = items
            self.model.mission_complete = False
            if flying_it:
                # In the air the autopilot flies on: its current item number is kept (within the new mission),
                # and MISSION_SET_CURRENT sends it elsewhere (AP_Mission keeps running on a new upload).
                self.model.mission_seq = min(self.model.mission_seq, len(items) - 1)
            else:
                self.model.mission_running = False
                self.model.mission_seq = 0
        else:
            self.stores[mtype] = items
            if mtype == mavlink2.MAV_MISSION_TYPE_RALLY:
                self.model.rally = self.rally_places(items)
        self.uploads_accepted += 1
        self._ack(mav, peer, mavlink2.MAV_MISSION_ACCEPTED, mtype)

    def abandon_upload(self) -> None:
        """The autopilot restarted: an upload under way is gone (what it had stored stays)."""
        self._rx = None

    def tick(self, mav: Any, now: float) -> None:
        rx = self._rx
        if rx is None or now < rx["deadline"]:
            return
        rx["tries"] += 1
        if rx["tries"] > REREQUEST_LIMIT:
            self._rx = None
            self._ack(mav, rx["peer"], mavlink2.MAV_MISSION_OPERATION_CANCELLED, rx["type"])
            return
        self._request(mav, now)


def kind_is_legacy(msg: Any) -> bool:
    return bool(msg.get_type() == "MISSION_ITEM")
