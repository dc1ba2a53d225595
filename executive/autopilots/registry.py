"""The flavours the executive knows, and which one a vehicle is: by HEARTBEAT.autopilot and HEARTBEAT.type.

A new flavour is one module making a :class:`~executive.autopilots.flavour.Flavour` and one :func:`register`
(the built-in ones are registered below). Registering defines its name as an :class:`Autopilot`, a choice for a
mission's ``autopilot:`` and the CLI's ``--autopilot``, and gives the link layer its quirks.
"""

from __future__ import annotations

from executive.autopilots.ardupilot import ARDUCOPTER, mode_numbers
from executive.autopilots.flavour import Flavour, VehicleClass
from executive.autopilots.identity import Autopilot
from executive.autopilots.px4 import PX4
from executive.mavlink.quirks import forget_link_quirks, register_link_quirks


class UnknownFlavour(Flavour):  # adds methods only: its fields, __init__ and frozenness are Flavour's
    """An autopilot no flavour is registered for (or none heard yet): ArduPilot's mode names and numbers, the
    strictest of everything else (every field of a read-back compared, no fence parameters)."""

    def mode_params(self, vehicle_type: int | None, name: str) -> tuple[float, ...] | None:
        return mode_numbers(vehicle_type, name)


UNKNOWN = UnknownFlavour(name=Autopilot.OTHER, mav_autopilot=None, label="an autopilot without a flavour",
                         roles=ARDUCOPTER.roles, listed=False)

_FLAVOURS: list[Flavour] = []


def register(flavour: Flavour) -> Flavour:
    """Make ``flavour`` known: its name a mission and the CLI may give, its vehicles flown with it."""
    if any(f.name == flavour.name and f.vehicle_classes == flavour.vehicle_classes for f in _FLAVOURS):
        raise ValueError(f"a flavour {flavour.name!r} for {sorted(flavour.vehicle_classes) or 'any vehicle'} "
                         "is registered already")
    if flavour.mav_autopilot is None:
        raise ValueError(f"flavour {flavour.name!r}: a registered flavour needs its HEARTBEAT.autopilot")
    if any((f.name == flavour.name) != (f.mav_autopilot == flavour.mav_autopilot) for f in _FLAVOURS):
        raise ValueError(f"flavour {flavour.name!r}: one name is one HEARTBEAT.autopilot, and one autopilot one name")
    register_link_quirks(flavour.mav_autopilot, flavour.link)
    Autopilot.define(flavour.name, flavour.mav_autopilot)
    _FLAVOURS.append(flavour)
    return flavour


def unregister(flavour: Flavour) -> None:
    """Forget ``flavour`` (a test's); its name too, once no flavour has it."""
    _FLAVOURS.remove(flavour)
    if not any(f.name == flavour.name for f in _FLAVOURS):
        Autopilot.forget(flavour.name)
    if flavour.mav_autopilot is not None and not any(f.mav_autopilot == flavour.mav_autopilot for f in _FLAVOURS):
        forget_link_quirks(flavour.mav_autopilot)


def flavours() -> tuple[Flavour, ...]:
    """Every registered flavour, in the order registered."""
    return tuple(_FLAVOURS)


def autopilot_names() -> tuple[str, ...]:
    """The autopilots a mission or the CLI may name (without ``any``), in the order registered."""
    return tuple(dict.fromkeys(f.name for f in _FLAVOURS if f.listed))


def flavour_for(autopilot: Autopilot | Flavour | str | None, vehicle_type: int | None = None) -> Flavour:
    """The flavour of ``autopilot`` on a vehicle of MAV_TYPE ``vehicle_type``: the one naming its vehicle class,
    else the one for any class, else the autopilot's first. :data:`UNKNOWN` for ``any``, ``other``, an
    autopilot no flavour is registered for, or None (no HEARTBEAT yet)."""
    if isinstance(autopilot, Flavour):
        return autopilot
    candidates = [f for f in _FLAVOURS if f.name == autopilot] if autopilot else []
    if not candidates:
        return UNKNOWN
    vehicle_class = VehicleClass.of(vehicle_type)
    return next((f for f in candidates if f.serves(vehicle_class)),
                next((f for f in candidates if not f.vehicle_classes), candidates[0]))


def flavour_of(mav_autopilot: int | None, vehicle_type: int | None = None) -> Flavour:
    """The flavour of a HEARTBEAT: its ``autopilot`` and ``type`` fields."""
    return flavour_for(Autopilot.of(mav_autopilot), vehicle_type)


for _builtin in (ARDUCOPTER, PX4):
    register(_builtin)
