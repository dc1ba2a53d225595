"""One object per autopilot flavour: everything the executive knows of one autopilot on one class of vehicle.

As QGroundControl's FirmwarePlugin: a flavour holds its modes and their roles, how many mission items it
stores, what it keeps of each (its :class:`~executive.autopilots.storage.Storage`), its fence parameters, its
photo item, how it encodes parameters, and its quirks. It is keyed on HEARTBEAT.autopilot (MAV_AUTOPILOT) and
HEARTBEAT.type (MAV_TYPE, as a :class:`VehicleClass`), so a fixed-wing can differ from a copter of the same
autopilot. A new flavour is one module that makes one, and one :func:`~executive.autopilots.registry.register`.
"""

from __future__ import annotations

import enum
from collections.abc import Mapping
from dataclasses import dataclass, field
from typing import NamedTuple

from pymavlink.dialects.v20 import ardupilotmega as mavlink

from executive.autopilots.identity import Autopilot
from executive.autopilots.modes import ModeRoles
from executive.autopilots.storage import STRICT, Storage
from executive.mavlink.mission_items import MissionItem
from executive.mavlink.quirks import NONE, LinkQuirks


class VehicleClass(enum.StrEnum):
    """What HEARTBEAT.type (MAV_TYPE) says the vehicle is, as far as a flavour differs by it."""

    MULTIROTOR = "multirotor"
    HELICOPTER = "helicopter"
    FIXED_WING = "fixed_wing"
    VTOL = "vtol"
    ROVER = "rover"
    BOAT = "boat"
    SUBMARINE = "submarine"
    OTHER = "other"

    @classmethod
    def of(cls, mav_type: int | None) -> VehicleClass | None:
        """The class of a HEARTBEAT's ``type`` (None: no HEARTBEAT yet)."""
        if mav_type is None:
            return None
        return _CLASSES.get(mav_type, cls.OTHER)


M = mavlink
_CLASSES = {
    **dict.fromkeys((M.MAV_TYPE_QUADROTOR, M.MAV_TYPE_COAXIAL, M.MAV_TYPE_HEXAROTOR, M.MAV_TYPE_OCTOROTOR,
                     M.MAV_TYPE_TRICOPTER, M.MAV_TYPE_DODECAROTOR, M.MAV_TYPE_DECAROTOR), VehicleClass.MULTIROTOR),
    M.MAV_TYPE_HELICOPTER: VehicleClass.HELICOPTER,
    M.MAV_TYPE_FIXED_WING: VehicleClass.FIXED_WING,
    **dict.fromkeys((M.MAV_TYPE_VTOL_DUOROTOR, M.MAV_TYPE_VTOL_QUADROTOR, M.MAV_TYPE_VTOL_TILTROTOR,
                     M.MAV_TYPE_VTOL_RESERVED2, M.MAV_TYPE_VTOL_RESERVED3, M.MAV_TYPE_VTOL_RESERVED4,
                     M.MAV_TYPE_VTOL_RESERVED5), VehicleClass.VTOL),
    M.MAV_TYPE_GROUND_ROVER: VehicleClass.ROVER,
    M.MAV_TYPE_SURFACE_BOAT: VehicleClass.BOAT,
    M.MAV_TYPE_SUBMARINE: VehicleClass.SUBMARINE,
}


class FenceSwitch(NamedTuple):  # a named tuple: one compiled method at import, where a frozen dataclass has six
    """The parameter that says whether the autopilot enforces its fence, and the values that mean "off"."""

    name: str
    off: tuple[float, ...]


class ReturnAltitude(NamedTuple):
    """The parameter of the altitude above home an RTL climbs to before it flies home (where the vehicle is
    lower), and its units per metre."""

    name: str
    per_metre: float
    whole: bool = False  # an integer parameter: set in whole units

    def value(self, altitude_m: float) -> float:
        return float(round(altitude_m * self.per_metre)) if self.whole else round(altitude_m * self.per_metre, 6)


def image_start_capture() -> MissionItem:
    """MAV_CMD_IMAGE_START_CAPTURE for one image (param3): the MAVLink camera protocol's photo."""
    return MissionItem(mavlink.MAV_CMD_IMAGE_START_CAPTURE, frame=mavlink.MAV_FRAME_MISSION, param3=1)


@dataclass(frozen=True)
class Flavour:
    """One autopilot on one class of vehicle. The defaults are the strictest: a flavour states what it allows."""

    name: str  # what a mission's ``autopilot:`` and ``--autopilot`` say; several flavours may share one
    mav_autopilot: int | None  # HEARTBEAT.autopilot (None: the fallback for one no flavour is registered for)
    label: str  # what it is called to a user: "ArduCopter"
    roles: ModeRoles
    # The vehicle classes it is for; empty: any the autopilot's other flavours do not name.
    vehicle_classes: frozenset[VehicleClass] = frozenset()
    # DO_SET_MODE's params for each mode, by name (a subclass may compute them instead: mode_params).
    modes: Mapping[str, tuple[float, ...]] = field(default_factory=dict)
    mission_capacity: int | None = None  # items it stores, home included (None: not known)
    measured_on: str = ""  # where mission_capacity was measured: said with it
    storage: Storage = STRICT
    fence_switch: FenceSwitch | None = None  # None: it has no fence parameters the executive writes
    return_altitude: ReturnAltitude | None = None  # None: the executive cannot set its RTL altitude
    photo: MissionItem = field(default_factory=image_start_capture)  # one photo, in a mission
    waypoint_yaw: float = 0.0  # a built NAV_WAYPOINT's param4
    # Integer parameters sent bytewise (MAV_PROTOCOL_CAPABILITY_PARAM_ENCODE_BYTEWISE), not cast to float.
    params_bytewise: bool = False
    ekf_status_always: bool = False  # it always streams EKF_STATUS_REPORT: ready without one is a guess
    # What to say where a mission parameter is not kept per item, by (MAV_CMD, field); {value} and {kept}.
    not_kept: Mapping[tuple[int, str], str] = field(default_factory=dict)
    link: LinkQuirks = NONE
    listed: bool = True  # a choice for ``autopilot:`` and ``--autopilot`` (the fallback is not)

    @property
    def autopilot(self) -> Autopilot:
        return Autopilot(self.name)

    def serves(self, vehicle_class: VehicleClass | None) -> bool:
        """Whether this flavour names ``vehicle_class`` as its own."""
        return vehicle_class is not None and vehicle_class in self.vehicle_classes

    def mode_params(self, vehicle_type: int | None, name: str) -> tuple[float, ...] | None:
        """DO_SET_MODE's params for mode ``name`` on a vehicle of MAV_TYPE ``vehicle_type``; None: no such mode."""
        return self.modes.get(name)

    def fence_parameters(self, max_altitude_m: float, max_distance_m: float, shapes: bool,
                         action: str) -> list[tuple[str, float]]:
        """(name, value) to write, in order, to enforce a fence of this ceiling, radius, uploaded shapes (or
        not) and breach action (a FenceAction's value); 0: none. Empty: it has no such parameters."""
        return []

    def __str__(self) -> str:
        return self.label
