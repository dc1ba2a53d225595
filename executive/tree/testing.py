"""The fakes a leaf's unit test uses: a fake vehicle interface, telemetry snapshots and the blackboard.

Shipped with the package so that a plugin's leaves are tested the way bt-exec's own are (README, "Your own
leaves"). Behaviours see exactly what they see in flight (a Snapshot on ``telemetry``,
and an object with the vehicle interface given to ``setup(vehicle=...)``);
the test decides what every command answers and records what was sent.
``FakeVehicle`` satisfies :class:`executive.vehicle.interface.VehicleInterface` (mypy
checks it, below).
"""

from __future__ import annotations

import dataclasses
from typing import Any

import py_trees
from pymavlink.dialects.v20 import ardupilotmega as mavlink

from executive.autopilots.flavour import Flavour
from executive.autopilots.identity import Autopilot
from executive.autopilots.modes import ModeRoles
from executive.autopilots.registry import flavour_for
from executive.mavlink.commands import CommandResult
from executive.mavlink.endpoint import Endpoint
from executive.mavlink.mission_items import MissionItem
from executive.mavlink.mission_transfer import DEFAULT_TIMEOUTS, TransferKind, TransferResult, TransferTimeouts
from executive.mavlink.parameters import ParamResult
from executive.mavlink.snapshot import Snapshot
from executive.tree import blackboard
from executive.vehicle.interface import MISSION, RefusedParameter, RefusedRequest, VehicleInterface

ACCEPTED = CommandResult.ACCEPTED
FAILED = CommandResult.FAILED
TEMP_REJECTED = CommandResult.TEMPORARILY_REJECTED
DENIED = CommandResult.DENIED
TIMEOUT = CommandResult.TIMEOUT
RELINQUISHED = CommandResult.NOT_IN_CONTROL

HOME = (-30.0720, -51.1200)


def snapshot(**kw: Any) -> Snapshot:
    """A ready, disarmed ArduCopter at home, unless told otherwise."""
    base = dict(time=0.0, link_ok=True, heartbeat_age_s=0.1, heartbeats=10, target_system=1,
                target_component=1, mav_autopilot=mavlink.MAV_AUTOPILOT_ARDUPILOTMEGA,
                vehicle_type=mavlink.MAV_TYPE_QUADROTOR,
                system_status=mavlink.MAV_STATE_STANDBY, mode="STABILIZE", armed=False,
                battery_voltage_v=12.5, battery_current_a=0.5, battery_remaining_pct=100.0,
                lat_deg=HOME[0], lon_deg=HOME[1], alt_msl_m=70.0, alt_rel_m=0.0, gps_fix_type=3,
                satellites_visible=12, home_lat_deg=HOME[0], home_lon_deg=HOME[1], home_alt_msl_m=70.0,
                landed_state=mavlink.MAV_LANDED_STATE_ON_GROUND,
                ekf_flags=mavlink.EKF_ATTITUDE | mavlink.EKF_POS_HORIZ_ABS | mavlink.EKF_POS_VERT_ABS)
    base.update(kw)
    return Snapshot(**base)


def flying(**kw: Any) -> Snapshot:
    base = dict(armed=True, mode="AUTO", alt_rel_m=40.0, landed_state=mavlink.MAV_LANDED_STATE_IN_AIR,
                system_status=mavlink.MAV_STATE_ACTIVE)
    base.update(kw)
    return snapshot(**base)


US = (1, 191)  # the executive's sysid and compid (MAV_COMP_ID_ONBOARD_COMPUTER)


class FakeEndpoint:
    """What a protocol exchange needs of the link (executive.mavlink.endpoint.Endpoint), with no port: it
    records every message sent, every handler added and every notify."""

    def __init__(self, target: tuple[int, int] = (1, 1)) -> None:
        self.mav = mavlink.MAVLink(None, srcSystem=US[0], srcComponent=US[1])
        self.target_system: int | None = target[0]
        self.target_component: int | None = target[1]
        self.sent: list[Any] = []
        self.handlers: list[Any] = []
        self.notified = 0

    def send(self, msg: Any) -> None:
        self.sent.append(msg)

    def add_handler(self, handler: Any) -> None:
        self.handlers.append(handler)

    def notify(self) -> None:
        self.notified += 1

    def addressed_to_us(self, msg: Any) -> bool:
        return getattr(msg, "target_system", 0) in (0, US[0]) and getattr(msg, "target_component", 0) in (0, US[1])

    def of_type(self, kind: str) -> list[Any]:
        return [m for m in self.sent if m.get_type() == kind]


class FakeRequest:
    def __init__(self, name: str, *args: Any) -> None:
        self.name = name
        self.args = args
        self.result: CommandResult | None = None
        self.finished = False
        self.cancelled = False

    @property
    def accepted(self) -> bool:
        return self.result == ACCEPTED

    def finish(self, result: CommandResult = ACCEPTED) -> None:
        self.result = result
        self.finished = True

    def cancel(self) -> None:
        self.cancelled = True
        self.finished = True
        self.result = CommandResult.CLIENT_CANCELLED


class FakeTransfer:
    def __init__(self, kind: TransferKind, items: list[MissionItem] | None = None,
                 sent: list[tuple[Any, ...]] | None = None, mission_type: int = 0) -> None:
        self._sent = sent if sent is not None else []
        self.kind = kind
        self.mission_type = mission_type
        self.items = list(items or [])
        self.total = len(self.items)
        self.done_items = 0
        self.outcome: TransferResult | None = None
        self.finished = False
        self.seconds: float | None = None
        self.cancelled = False
        self.last_item_requested = False
        self.detail = ""

    @property
    def ok(self) -> bool:
        return self.outcome is TransferResult.ACCEPTED

    def finish(self, outcome: TransferResult | str = TransferResult.ACCEPTED, items: list[MissionItem] | None = None,
               seconds: float = 0.1) -> None:
        if items is not None:
            self.items = list(items)
            self.total = len(self.items)
        self.outcome = TransferResult(outcome)
        self.done_items = self.total if self.outcome is TransferResult.ACCEPTED else self.done_items
        self.seconds = seconds
        self.finished = True

    def cancel(self) -> None:
        if self.finished:
            return
        self._sent.append(("cancel", self.kind))
        self.cancelled = True
        self.finish(TransferResult.CANCELLED)


class FakeParameter:
    """A parameter request a test answers with ``finish(held)``: the value the autopilot holds (or None: no answer).

    With a value wanted and a different one held, the result is WRITTEN (``refuse=True``: REFUSED)."""

    def __init__(self, name: str, wanted: float | None) -> None:
        self.name = name
        self.wanted = wanted
        self.finished = False
        self.result: ParamResult | None = None
        self.before: float | None = None
        self.value_now: float | None = None
        self.cancelled = False

    def finish(self, held: float | None, refuse: bool = False) -> None:
        self.finished = True
        if held is None:
            self.result = ParamResult.TIMEOUT
            return
        self.before = held
        if self.wanted is None or held == self.wanted:
            self.result, self.value_now = ParamResult.UNCHANGED, held
        elif refuse:
            self.result, self.value_now = ParamResult.REFUSED, held
        else:
            self.result, self.value_now = ParamResult.WRITTEN, self.wanted

    def cancel(self) -> None:
        self.cancelled = True
        if not self.finished:
            self.finished = True
            self.result = ParamResult.CANCELLED


class FakeVehicle:
    """The Vehicle interface, recording every call in ``sent``."""

    def __init__(self, autopilot: Autopilot | None = Autopilot.ARDUPILOT, vehicle_type: int | None = None) -> None:
        self.autopilot = autopilot
        self.vehicle_type = vehicle_type  # HEARTBEAT.type (None: a flavour's own choice among its vehicles)
        self.sent: list[tuple[Any, ...]] = []
        self.requests: list[FakeRequest] = []
        self.transfers: list[FakeTransfer] = []
        self.commanded_mode: str | None = None
        self._pending: FakeRequest | None = None
        self.relinquished_reason: str | None = None
        self.parameters: list[FakeParameter] = []

    @property
    def flavour(self) -> Flavour:
        return flavour_for(self.autopilot, self.vehicle_type)

    @property
    def modes(self) -> ModeRoles:
        return self.flavour.roles

    @property
    def last(self) -> FakeRequest:
        return self.requests[-1]

    def _request(self, name: str, *args: Any, command: int = 0) -> FakeRequest | RefusedRequest:
        if self.relinquished_reason is not None:
            return RefusedRequest(command)
        self.sent.append((name, *args))
        req = FakeRequest(name, *args)
        self.requests.append(req)
        return req

    def set_mode(self, name: str) -> FakeRequest | RefusedRequest:
        if self.flavour.mode_params(self.vehicle_type, name) is None:  # as Vehicle.set_mode: nothing sent
            return RefusedRequest(mavlink.MAV_CMD_DO_SET_MODE, CommandResult.UNSUPPORTED)
        req = self._request("set_mode", name, command=mavlink.MAV_CMD_DO_SET_MODE)
        if isinstance(req, FakeRequest):
            self._pending = req
        return req

    def arm(self, force: bool = False) -> FakeRequest | RefusedRequest:
        return self._request("arm", command=mavlink.MAV_CMD_COMPONENT_ARM_DISARM)

    def disarm(self, force: bool = False) -> FakeRequest | RefusedRequest:
        return self._request("disarm", command=mavlink.MAV_CMD_COMPONENT_ARM_DISARM)

    def start_mission(self, first: int = 0, last: int = 0) -> FakeRequest | RefusedRequest:
        return self._request("start_mission", command=mavlink.MAV_CMD_MISSION_START)

    def request_message(self, message_id: int) -> FakeRequest | RefusedRequest:
        return self._request("request_message", message_id, command=mavlink.MAV_CMD_REQUEST_MESSAGE)

    def command(self, command: int, *params: float, **kw: Any) -> FakeRequest | RefusedRequest:
        return self._request("command", command, *params, command=command)

    def mission_replaced(self) -> None:
        self.sent.append(("mission_replaced",))

    def set_mission_current(self, seq: int) -> bool:
        if self.relinquished_reason is not None:
            return False
        self.sent.append(("set_current", seq))
        return True

    def mode_state(self) -> tuple[str | None, str | None]:
        if self._pending is not None and self._pending.finished:
            if self._pending.accepted:
                self.commanded_mode = self._pending.args[0]
            self._pending = None
        return self.commanded_mode, (self._pending.args[0] if self._pending else None)

    def mode_shown(self, name: str) -> None:
        if self._pending is not None and self._pending.args[0] == name:
            self._pending = None
        self.commanded_mode = name

    def upload_mission(self, items: list[MissionItem], timeouts: TransferTimeouts = DEFAULT_TIMEOUTS,
                       mission_type: int = MISSION) -> FakeTransfer:
        if self.relinquished_reason is not None:
            t = FakeTransfer(TransferKind.UPLOAD, items, self.sent)
            t.finish(TransferResult.NOT_IN_CONTROL)
            return t
        self.sent.append(("upload", len(items)) + ((mission_type,) if mission_type != MISSION else ()))
        t = FakeTransfer(TransferKind.UPLOAD, items, self.sent, mission_type)
        self.transfers.append(t)
        return t

    def download_mission(self, timeouts: TransferTimeouts = DEFAULT_TIMEOUTS,
                         mission_type: int = MISSION) -> FakeTransfer:
        if self.relinquished_reason is not None:
            t = FakeTransfer(TransferKind.DOWNLOAD, sent=self.sent)
            t.finish(TransferResult.NOT_IN_CONTROL)
            return t
        self.sent.append(("download",) + ((mission_type,) if mission_type != MISSION else ()))
        t = FakeTransfer(TransferKind.DOWNLOAD, sent=self.sent, mission_type=mission_type)
        self.transfers.append(t)
        return t

    def parameter(self, name: str, value: float | None = None) -> FakeParameter | RefusedParameter:
        if self.relinquished_reason is not None and value is not None:
            return RefusedParameter(name)
        self.sent.append(("parameter", name) + ((value,) if value is not None else ()))
        request = FakeParameter(name, value)
        self.parameters.append(request)
        return request

    def relinquish(self, reason: str) -> None:
        if self.relinquished_reason is None:  # as Vehicle.relinquish: the first reason stands
            self.relinquished_reason = reason
            self.sent.append(("relinquish",))

    @property
    def in_control(self) -> bool:
        return self.relinquished_reason is None


def _endpoint_satisfies_the_protocol(fake: FakeEndpoint) -> Endpoint:
    return fake


def _satisfies_the_protocol(fake: FakeVehicle) -> VehicleInterface:
    return fake  # mypy: FakeVehicle is a VehicleInterface


class Board:
    """Blackboard set up as the runner would, with a fake vehicle."""

    def __init__(self, vehicle: FakeVehicle | None = None) -> None:
        blackboard.reset()
        self.vehicle = vehicle or FakeVehicle()
        self._set_up: set[int] = set()
        blackboard.write("emergency", ())
        blackboard.write("emergency_detail", {})
        blackboard.write("requests", ())
        # The first snapshot's HEARTBEAT.autopilot is the fake vehicle's, as the link's is the autopilot found.
        found = self.vehicle.autopilot
        heard = (mavlink.MAV_AUTOPILOT_ARDUPILOTMEGA if found is None else mavlink.MAV_AUTOPILOT_GENERIC
                 if found.mav_autopilot is None else found.mav_autopilot)
        kind = {} if self.vehicle.vehicle_type is None else {"vehicle_type": self.vehicle.vehicle_type}
        self.set(snapshot(mav_autopilot=heard, **kind))

    def set(self, snap: Snapshot) -> Snapshot:
        blackboard.write("telemetry", snap)
        return snap

    def update(self, **kw: Any) -> Snapshot:
        return self.set(dataclasses.replace(self.get("telemetry"), **kw))

    def get(self, key: str) -> Any:
        return blackboard.read(key)

    def put(self, key: str, value: Any) -> None:
        blackboard.write(key, value)

    def setup(self, behaviour: py_trees.behaviour.Behaviour) -> None:
        """What the runner's ``BehaviourTree.setup(vehicle=...)`` does, for one behaviour and its children."""
        for node in behaviour.iterate():
            if id(node) not in self._set_up:
                node.setup(vehicle=self.vehicle)
                self._set_up.add(id(node))

    def tick(self, behaviour: py_trees.behaviour.Behaviour) -> py_trees.common.Status:
        self.setup(behaviour)
        behaviour.tick_once()
        return behaviour.status


Status = py_trees.common.Status
__all__ = ["Board", "FakeEndpoint", "FakeVehicle", "FakeRequest", "FakeTransfer", "FakeParameter", "snapshot",
           "flying", "Status", "ACCEPTED", "FAILED", "TEMP_REJECTED", "DENIED", "TIMEOUT", "RELINQUISHED",
           "Autopilot", "HOME", "US"]
