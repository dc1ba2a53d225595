"""The vehicle interface (:mod:`executive.vehicle.interface`) on a MAVLink link: :class:`Vehicle`.

Its commands, transfers and parameter requests are completed by the link's
reader thread. Once :meth:`Vehicle.relinquish` is called (a pilot or the
autopilot's own failsafe took over) nothing more is ever sent: every command
comes back ``NOT_IN_CONTROL`` and every transfer, upload or download, too,
without touching the link.
"""

from __future__ import annotations

import logging
from collections.abc import Callable
from typing import TYPE_CHECKING

from pymavlink.dialects.v20 import ardupilotmega as mavlink

from executive.autopilots.flavour import Flavour
from executive.autopilots.identity import Autopilot
from executive.autopilots.modes import ModeRoles
from executive.autopilots.registry import flavour_of
from executive.mavlink.commands import CommandRequest, CommandResult
from executive.mavlink.mission_current import send_set_current
from executive.mavlink.mission_download import MissionDownload
from executive.mavlink.mission_items import MissionItem
from executive.mavlink.mission_transfer import (
    DEFAULT_TIMEOUTS,
    RefusedTransfer,
    TransferKind,
    TransferResult,
    TransferTimeouts,
)
from executive.mavlink.mission_upload import MissionUpload
from executive.mavlink.names import command_name
from executive.mavlink.parameters import ParameterRequest
from executive.schema.clock import monotonic
from executive.vehicle.interface import MISSION, RefusedParameter, RefusedRequest

if TYPE_CHECKING:
    from executive.mavlink.link import MavlinkLink

log = logging.getLogger("bt_exec.vehicle")

# MAV_CMD_COMPONENT_ARM_DISARM's param2 that forces the change past the autopilot's checks.
ARM_DISARM_FORCE = 21196


class Vehicle:
    """Acts on the autopilot through a :class:`~executive.mavlink.link.MavlinkLink`."""

    def __init__(self, link: MavlinkLink, clock: Callable[[], float] = monotonic) -> None:
        self._link = link
        self._clock = clock
        self.commanded_mode: str | None = None
        self.pending_mode: str | None = None
        self._pending_mode_request: CommandRequest | None = None
        self.relinquished_reason: str | None = None

    # -- identity ------------------------------------------------------------
    @property
    def autopilot(self) -> Autopilot | None:
        return Autopilot.of(self._link.mav_autopilot)

    @property
    def flavour(self) -> Flavour:
        """What the executive knows of this autopilot on this vehicle (HEARTBEAT.autopilot and type)."""
        return flavour_of(self._link.mav_autopilot, self._link.vehicle_type)

    @property
    def modes(self) -> ModeRoles:
        return self.flavour.roles

    @property
    def in_control(self) -> bool:
        return self.relinquished_reason is None

    # -- commands --------------------------------------------------------------
    def command(self, command: int, *params: float, timeout_s: float = 1.0, retries: int = 3,
                label: str = "", second_ack_s: float = 0.0) -> CommandRequest | RefusedRequest:
        self._settle_mode()
        if self.relinquished_reason is not None:
            return RefusedRequest(command)
        log.info("command %s %s", command_name(command), label or _fmt(params))
        return CommandRequest(self._link, command, params, timeout_s, retries, second_ack_s).start(self._clock())

    def set_mode(self, name: str) -> CommandRequest | RefusedRequest:
        """MAV_CMD_DO_SET_MODE, answered by COMMAND_ACK (ArduPilot and PX4 both)."""
        number = self.flavour.mode_params(self._link.vehicle_type, name)
        if number is None:
            log.error("mode %s has no number on this autopilot (%s)", name, self.autopilot)
            return RefusedRequest(mavlink.MAV_CMD_DO_SET_MODE, CommandResult.UNSUPPORTED)
        req = self.command(mavlink.MAV_CMD_DO_SET_MODE, *number, label=name, second_ack_s=self.modes.second_ack_s)
        if isinstance(req, CommandRequest):
            self.pending_mode = name
            self._pending_mode_request = req
            if name == self.modes.mission:  # ArduPilot's MIS_RESTART 1 starts the mission again on entering AUTO
                self._link.store.note_own_mission_write()
        return req

    def mission_replaced(self) -> None:
        """The mission flying is now the one uploaded last: items reached before (the old one's, or heard while
        the vehicle was not yet sent on) no longer count in the telemetry."""
        self._link.store.forget_mission_progress()

    def set_mission_current(self, seq: int) -> bool:
        """Send the vehicle on to item ``seq`` of its mission (executive.mavlink.mission_current); no ack,
        MISSION_CURRENT shows it. False when not in control (nothing sent)."""
        if self.relinquished_reason is not None:
            return False
        log.info("MISSION_SET_CURRENT %d", seq)
        self._link.store.note_own_mission_write()
        return send_set_current(self._link, seq)

    def arm(self, force: bool = False) -> CommandRequest | RefusedRequest:
        return self.command(mavlink.MAV_CMD_COMPONENT_ARM_DISARM, 1, ARM_DISARM_FORCE if force else 0)

    def disarm(self, force: bool = False) -> CommandRequest | RefusedRequest:
        return self.command(mavlink.MAV_CMD_COMPONENT_ARM_DISARM, 0, ARM_DISARM_FORCE if force else 0)

    def start_mission(self, first: int = 0, last: int = 0) -> CommandRequest | RefusedRequest:
        req = self.command(mavlink.MAV_CMD_MISSION_START, first, last)
        if isinstance(req, CommandRequest):
            self._link.store.note_own_mission_write()
        return req

    def request_message(self, message_id: int) -> CommandRequest | RefusedRequest:
        return self.command(mavlink.MAV_CMD_REQUEST_MESSAGE, message_id, retries=1)

    def upload_mission(self, items: list[MissionItem], timeouts: TransferTimeouts = DEFAULT_TIMEOUTS,
                       mission_type: int = MISSION) -> MissionUpload | RefusedTransfer:
        if self.relinquished_reason is not None:
            return RefusedTransfer(TransferKind.UPLOAD, TransferResult.NOT_IN_CONTROL, items)
        if mission_type == MISSION:
            self._link.store.forget_mission_progress()
            self._link.store.note_own_mission_write(upload=len(items))
        upload = MissionUpload(self._link, items, mission_type=mission_type, timeouts=timeouts,
                               queue=self._link.transfers)
        upload.start(self._clock())
        return upload

    def download_mission(self, timeouts: TransferTimeouts = DEFAULT_TIMEOUTS,
                         mission_type: int = MISSION) -> MissionDownload | RefusedTransfer:
        if self.relinquished_reason is not None:
            return RefusedTransfer(TransferKind.DOWNLOAD, TransferResult.NOT_IN_CONTROL)
        download = MissionDownload(self._link, mission_type=mission_type, timeouts=timeouts,
                                   queue=self._link.transfers)
        download.start(self._clock())
        return download

    def parameter(self, name: str, value: float | None = None) -> ParameterRequest | RefusedParameter:
        """Read parameter ``name`` and, with ``value``, set it where it differs (PARAM_SET, confirmed)."""
        if self.relinquished_reason is not None and value is not None:
            return RefusedParameter(name)
        bytewise = self.flavour.params_bytewise
        return ParameterRequest(self._link, name, value, bytewise=bytewise).start(self._clock())

    def relinquish(self, reason: str) -> None:
        """Never command anything again in this run."""
        if self.relinquished_reason is None:
            self.relinquished_reason = reason
            log.warning("executive stops commanding: %s", reason)

    # -- modes -------------------------------------------------------------
    def _settle_mode(self) -> None:
        req = self._pending_mode_request
        if req is not None and req.finished:
            if req.accepted:
                self.commanded_mode = self.pending_mode
            self.pending_mode = None
            self._pending_mode_request = None

    def mode_state(self) -> tuple[str | None, str | None]:
        """(last accepted commanded mode, mode of a request still pending)."""
        self._settle_mode()
        return self.commanded_mode, self.pending_mode

    def mode_shown(self, name: str) -> None:
        """A HEARTBEAT sent after ``name`` was asked for shows it, its COMMAND_ACK lost: the commanded mode, as
        if accepted (PilotOverride watches the modes against it; none commanded, it watched nothing)."""
        if self.pending_mode == name and self._pending_mode_request is not None:
            self._pending_mode_request.cancel()
            self.pending_mode, self._pending_mode_request = None, None
        self.commanded_mode = name


def _fmt(params: tuple[float, ...]) -> str:
    return "(" + ", ".join(f"{p:g}" for p in params) + ")" if params else ""
