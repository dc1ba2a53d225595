"""Which autopilot the executive talks to, told from HEARTBEAT.autopilot (MAV_AUTOPILOT).

An :class:`Autopilot` is a name a mission and the CLI use (``autopilot: px4``). It is open: registering a
flavour (executive.autopilots.registry) defines its name, so a new autopilot needs no edit here.
"""

from __future__ import annotations

from typing import ClassVar

from pymavlink.dialects.v20 import ardupilotmega as mavlink


class Autopilot(str):
    """An autopilot's name; ``ANY`` is what a mission says when it flies on whichever is found, ``OTHER`` a
    MAV_AUTOPILOT the executive has no flavour for (it is held to the strictest).

    One object per name (``Autopilot("px4") is Autopilot.PX4``); an unknown name is a ValueError."""

    ARDUPILOT: ClassVar[Autopilot]
    PX4: ClassVar[Autopilot]
    OTHER: ClassVar[Autopilot]
    ANY: ClassVar[Autopilot]
    _by_name: ClassVar[dict[str, Autopilot]] = {}
    _by_number: ClassVar[dict[int, Autopilot]] = {}
    mav_autopilot: int | None

    def __new__(cls, name: str) -> Autopilot:
        try:
            return cls._by_name[name]
        except KeyError:
            raise ValueError(f"{name!r} is not a known autopilot (known: {', '.join(cls._by_name)})") from None

    def __getnewargs__(self) -> tuple[str]:
        return (str(self),)

    @classmethod
    def define(cls, name: str, mav_autopilot: int | None) -> Autopilot:
        """The autopilot called ``name`` whose HEARTBEAT.autopilot is ``mav_autopilot``, defined if new."""
        if name in cls._by_name:
            return cls._by_name[name]
        made = str.__new__(cls, name)
        made.mav_autopilot = mav_autopilot
        cls._by_name[name] = made
        if mav_autopilot is not None:
            cls._by_number.setdefault(mav_autopilot, made)
        return made

    @classmethod
    def forget(cls, name: str) -> None:
        """Undefine ``name`` (a flavour unregistered); the four built-in names stay."""
        made = cls._by_name.get(name)
        if made is None or made in (cls.ARDUPILOT, cls.PX4, cls.OTHER, cls.ANY):
            return
        del cls._by_name[name]
        if made.mav_autopilot is not None and cls._by_number.get(made.mav_autopilot) is made:
            del cls._by_number[made.mav_autopilot]

    @property
    def value(self) -> str:
        return str(self)

    def __repr__(self) -> str:
        return f"Autopilot({str(self)!r})"

    @classmethod
    def of(cls, mav_autopilot: int | None) -> Autopilot | None:
        """The autopilot of a HEARTBEAT's ``autopilot`` field (None: no HEARTBEAT yet)."""
        if mav_autopilot is None:
            return None
        return cls._by_number.get(mav_autopilot, cls.OTHER)

    def accepts(self, found: Autopilot | None) -> bool:
        """A mission for ``self`` may fly on ``found``."""
        return self is Autopilot.ANY or found is self

    def to_build_for(self) -> Autopilot:
        """The autopilot to build for without a vehicle: a mission for any autopilot is built (and its notes
        said) for the one that keeps least of it, ArduPilot."""
        return Autopilot.ARDUPILOT if self in (Autopilot.ANY, Autopilot.OTHER) else self


Autopilot.ARDUPILOT = Autopilot.define("ardupilot", mavlink.MAV_AUTOPILOT_ARDUPILOTMEGA)
Autopilot.PX4 = Autopilot.define("px4", mavlink.MAV_AUTOPILOT_PX4)
Autopilot.OTHER = Autopilot.define("other", None)
Autopilot.ANY = Autopilot.define("any", None)
