"""The vehicle interface: the only way behaviours act on the autopilot.

Behaviours get it from ``setup(vehicle=...)``, call these methods and poll
the handles they return (:class:`CommandHandle`, :class:`TransferHandle`,
:class:`ParameterHandle`) from ``update()``; whoever implements it completes
them (:class:`executive.vehicle.mavlink_vehicle.Vehicle` on a MAVLink link,
:class:`executive.tree.testing.FakeVehicle` in a unit test).

A vehicle that has relinquished control (a pilot or the autopilot's own
failsafe took over) sends nothing more: every command comes back
``NOT_IN_CONTROL`` (:class:`RefusedRequest`), and so does every transfer and
parameter write.
"""

from __future__ import annotations

from typing import Protocol

from pymavlink.dialects.v20 import ardupilotmega as mavlink

from executive.autopilots.flavour import Flavour
from executive.autopilots.identity import Autopilot
from executive.autopilots.modes import ModeRoles
from executive.mavlink.commands import CommandResult
from executive.mavlink.mission_items import MissionItem
from executive.mavlink.mission_transfer import DEFAULT_TIMEOUTS, TransferKind, TransferResult, TransferTimeouts
from executive.mavlink.names import command_name
from executive.mavlink.parameters import ParamResult

MISSION = mavlink.MAV_MISSION_TYPE_MISSION


class CommandHandle(Protocol):
    """What a behaviour polls after asking for a command."""

    @property
    def name(self) -> str: ...
    @property
    def finished(self) -> bool: ...
    @property
    def result(self) -> CommandResult | None: ...
    @property
    def accepted(self) -> bool: ...
    def cancel(self) -> None: ...


class TransferHandle(Protocol):
    """What a behaviour polls after asking for a mission transfer."""

    @property
    def kind(self) -> TransferKind: ...
    @property
    def finished(self) -> bool: ...
    @property
    def ok(self) -> bool: ...
    @property
    def outcome(self) -> TransferResult | None: ...
    @property
    def total(self) -> int: ...
    @property
    def done_items(self) -> int: ...
    @property
    def seconds(self) -> float | None: ...
    @property
    def last_item_requested(self) -> bool: ...
    @property
    def items(self) -> list[MissionItem]: ...
    @property
    def detail(self) -> str: ...
    def cancel(self) -> None:
        """Stop the transfer (the autopilot is told); nothing if it has ended."""


class ParameterHandle(Protocol):
    """What a behaviour polls after asking for a parameter (:class:`ParameterRequest`)."""

    @property
    def name(self) -> str: ...
    @property
    def finished(self) -> bool: ...
    @property
    def result(self) -> ParamResult | None: ...
    @property
    def before(self) -> float | None: ...
    @property
    def value_now(self) -> float | None: ...
    def cancel(self) -> None: ...


class VehicleInterface(Protocol):
    """Everything a behaviour may do to the autopilot: :class:`Vehicle`, or a test's fake."""

    @property
    def autopilot(self) -> Autopilot | None: ...
    @property
    def flavour(self) -> Flavour: ...
    @property
    def modes(self) -> ModeRoles: ...
    @property
    def in_control(self) -> bool: ...
    def command(self, command: int, *params: float, timeout_s: float = 1.0, retries: int = 3) -> CommandHandle: ...
    def set_mode(self, name: str) -> CommandHandle: ...
    def set_mission_current(self, seq: int) -> bool: ...
    def mission_replaced(self) -> None: ...
    def arm(self, force: bool = False) -> CommandHandle: ...
    def disarm(self, force: bool = False) -> CommandHandle: ...
    def start_mission(self, first: int = 0, last: int = 0) -> CommandHandle: ...
    def request_message(self, message_id: int) -> CommandHandle: ...
    def mode_state(self) -> tuple[str | None, str | None]: ...
    def mode_shown(self, name: str) -> None: ...
    def upload_mission(self, items: list[MissionItem], timeouts: TransferTimeouts = DEFAULT_TIMEOUTS,
                       mission_type: int = MISSION) -> TransferHandle: ...
    def download_mission(self, timeouts: TransferTimeouts = DEFAULT_TIMEOUTS,
                         mission_type: int = MISSION) -> TransferHandle: ...
    def parameter(self, name: str, value: float | None = None) -> ParameterHandle: ...
    def relinquish(self, reason: str) -> None: ...


class RefusedParameter:
    """Stands in for a parameter write never sent (after relinquish)."""

    finished = True
    result = ParamResult.NOT_IN_CONTROL
    before = None
    value_now = None

    def __init__(self, name: str) -> None:
        self.name = name

    def cancel(self) -> None:
        pass


class RefusedRequest:
    """Stands in for a command that was never sent: after relinquish (NOT_IN_CONTROL),
    or a mode this autopilot has no number for (UNSUPPORTED)."""

    finished = True
    progress = None
    accepted = False

    def __init__(self, command: int, result: CommandResult = CommandResult.NOT_IN_CONTROL) -> None:
        self.command = command
        self.result = result
        self.name = command_name(command)

    def cancel(self) -> None:
        pass
