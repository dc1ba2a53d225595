"""What an autopilot keeps of each mission item, and the read-back comparison built on it.

An autopilot gives back what it stored, not what it was sent. ArduPilot packs
each item into its own compact ``Mission_Command`` (AP_Mission::
mavlink_int_to_mission_cmd) and rebuilds a MISSION_ITEM_INT from it on
download (mission_cmd_to_mavlink_int): a waypoint's hold time comes back in
whole seconds, its acceptance radius, pass radius and yaw as 0, altitudes in
centimetres, and a command without a position in frame 0. PX4 keeps float32
params and altitudes but reports frame 3 as 6 (GLOBAL_RELATIVE_ALT_INT).

For every command a :class:`Kept` entry says, field by field, what survives;
:func:`stored_form` applies it to what was sent, and :func:`compare_readback`
compares that prediction with what came back. A command missing from a
flavour's table is compared strictly (every field, exact frame). Each flavour's
table is in its own module (executive.autopilots.ardupilot, .px4).
"""

from __future__ import annotations

import enum
import math
import struct
from dataclasses import dataclass
from typing import NamedTuple

from pymavlink.dialects.v20 import ardupilotmega as mavlink

from executive.mavlink.mission_items import MissionItem
from executive.mavlink.names import command_name, frame_name


class Keep(enum.StrEnum):
    """How an autopilot keeps one field of a mission item."""

    F32 = "f32"     # float32, exact
    INT = "int"     # a whole number, the fraction dropped (C float -> integer conversion)
    DROP = "drop"   # not stored: reads back 0
    SIGN = "sign"   # only its sign: -1 if negative, else 1
    FLAG = "flag"   # only "positive or not": 1 or 0
    CM = "cm"       # hundredths, the rest dropped (ArduPilot stores altitudes in cm)
    POS = "pos"     # lat/lon in degE7, exact
    F32_INT = "f32int"  # an integer field kept as a float32 (PX4 keeps param5/6 of a command without a position so)


# Short names for the flavours' tables.
F32, INT, DROP, SIGN, FLAG = Keep.F32, Keep.INT, Keep.DROP, Keep.SIGN, Keep.FLAG
CM, POS, F32_INT = Keep.CM, Keep.POS, Keep.F32_INT


def _f32(v: float) -> float:
    return float(struct.unpack("<f", struct.pack("<f", v))[0])


def _keep(rule: Keep, v: float) -> float:
    if rule in (F32, POS):
        return _f32(v) if isinstance(v, float) else v
    if rule == F32_INT:
        return float(int(_f32(float(v))))
    if rule == DROP:
        return 0.0
    if math.isnan(v):
        return v
    if rule == INT:
        return float(math.trunc(_f32(v)))
    if rule == SIGN:
        return -1.0 if v < 0 else 1.0
    if rule == FLAG:
        return 1.0 if v > 0 else 0.0
    if rule == CM:
        return math.trunc(_f32(_f32(v) * 100.0)) / 100.0
    raise ValueError(rule)


class Kept(NamedTuple):  # a named tuple: one compiled method at import, where a frozen dataclass has six
    """How one MAV_CMD is stored: its four params, x/y, z, and whether it has a position."""

    params: tuple[Keep, Keep, Keep, Keep] = (F32, F32, F32, F32)
    location: bool = False  # x, y, z are a position (frame applies)
    xy: Keep = DROP          # for commands without a position: how x and y are kept
    z: Keep = DROP


@dataclass(frozen=True)
class Storage:
    """One autopilot's way of keeping a mission.

    ``frames`` maps a sent frame to the one a command with a position reads
    back in; ``unlocated_frame`` is what a command without one reads back in
    (None: the frame as sent). A command not in ``kept`` keeps its frame.
    """

    name: str
    kept: dict[int, Kept]
    home_slot: bool
    frames: dict[int, int]
    unlocated_frame: int | None = None
    other: Kept | None = None  # how a command not in ``kept`` is kept (None: compared strictly)
    # Mission types whose read-back does not show the frame the autopilot acts on: a list found on board
    # cannot be known to be ours, so it is uploaded again.
    hidden_frames: frozenset[int] = frozenset()

    def frame_unseen(self, mission_type: int) -> bool:
        """Whether a read-back of ``mission_type`` leaves the frame kept unknown."""
        return mission_type in self.hidden_frames

    def kept_for(self, command: int) -> Kept | None:
        return self.kept.get(command, self.other)

    def frame(self, command: int, frame: int) -> int:
        kept = self.kept_for(command)
        if kept is None:
            return frame
        if not kept.location:
            return frame if self.unlocated_frame is None else self.unlocated_frame
        return self.frames.get(frame, frame)


STRICT = Storage("strict", {}, home_slot=False, frames={})


def stored_form(item: MissionItem, storage: Storage) -> MissionItem:
    """What ``storage`` will give back for ``item``."""
    kept = storage.kept_for(item.command)
    frame = storage.frame(item.command, item.frame)
    if kept is None:
        p1, p2, p3, p4 = (_f32(p) for p in _params(item))
        return MissionItem(item.command, frame, p1, p2, p3, p4, item.x, item.y, _f32(item.z), 0, 1,
                           item.mission_type)
    p1, p2, p3, p4 = (_keep(rule, p) for rule, p in zip(kept.params, _params(item)))
    if kept.location:
        x, y, z = item.x, item.y, _keep(kept.z, item.z)
    else:
        x = int(_keep(kept.xy, item.x)) if kept.xy != DROP else 0
        y = int(_keep(kept.xy, item.y)) if kept.xy != DROP else 0
        z = _keep(kept.z, item.z)
    return MissionItem(item.command, frame, p1, p2, p3, p4, x, y, z, 0, 1, item.mission_type)


def _params(item: MissionItem) -> tuple[float, float, float, float]:
    return (item.param1, item.param2, item.param3, item.param4)


class Mismatch:
    """The first difference between what was sent and what the autopilot holds. (A plain class: only a read-back
    that differs makes one, and a dataclass's methods would be compiled at every start-up.)"""

    __slots__ = ("command", "expected", "field", "sent", "seq", "stored")

    def __init__(self, seq: int | None, command: int | None, field: str, sent: object, stored: object,
                 expected: object = None) -> None:
        self.seq = seq
        self.command = command
        self.field = field
        self.sent = sent
        self.stored = stored
        self.expected = expected  # what this autopilot should have kept, when it is not what was sent

    def __repr__(self) -> str:
        return f"Mismatch(item {self.seq}: {self})"

    def __str__(self) -> str:
        if self.seq is None:
            return f"autopilot holds {self.stored} items, {self.sent} were sent"
        head = f"item {self.seq} ({command_name(self.command)})"
        if self.field == "command":
            return f"{head}: command sent {self.sent} ({command_name(self.sent)}), " \
                   f"stored {self.stored} ({command_name(self.stored)})"
        if self.field == "frame":
            text = f"{head}: frame sent {self.sent} ({frame_name(self.sent)}), " \
                   f"stored {self.stored} ({frame_name(self.stored)})"
            if self.expected is not None:
                text += f", expected {self.expected} ({frame_name(self.expected)})"
            return text
        text = f"{head}: {self.field} sent {_num(self.sent)}, stored {_num(self.stored)}"
        if self.expected is not None:
            text += f" (the autopilot keeps {_num(self.expected)})"
        return text


def _num(v: object) -> str:
    if isinstance(v, float):
        return f"{v:.7g}"
    return str(v)


# Tolerances: positions to 1e-7 degree (one degE7 unit), altitudes to 1 cm, params to float32.
_ALT_TOL_M = 0.01 + 1e-4
_PARAM_TOL = 1e-6


def _same(a: float, b: float, tol: float, relative: bool = True) -> bool:
    if math.isnan(a) or math.isnan(b):
        return math.isnan(a) and math.isnan(b)
    return abs(a - b) <= (tol * max(1.0, abs(a)) if relative else tol)


def compare_readback(sent: list[MissionItem], got: list[MissionItem], storage: Storage) -> Mismatch | None:
    """None when ``got`` (downloaded) is what ``storage`` would hold of ``sent``; else the first difference.

    With a home slot (ArduPilot's missions; not its fence or rally points) seq 0 is the autopilot's home and is
    not compared.
    """
    if len(sent) != len(got):
        return Mismatch(None, None, "count", len(sent), len(got))
    home_slot = storage.home_slot and bool(sent) and sent[0].mission_type == mavlink.MAV_MISSION_TYPE_MISSION
    for seq in range(1 if home_slot else 0, len(sent)):
        mismatch = _compare_item(seq, sent[seq], got[seq], storage)
        if mismatch is not None:
            return mismatch
    return None


def _compare_item(seq: int, sent: MissionItem, got: MissionItem, storage: Storage) -> Mismatch | None:
    if sent.command != got.command:
        return Mismatch(seq, sent.command, "command", sent.command, got.command)
    want = stored_form(sent, storage)
    if want.frame != got.frame:
        return Mismatch(seq, sent.command, "frame", sent.frame, got.frame,
                        want.frame if want.frame != sent.frame else None)
    kept = storage.kept_for(sent.command)
    located = kept is None or kept.location
    for name in ("x", "y"):
        w, g = getattr(want, name), getattr(got, name)
        if w != g:
            label = {"x": "latitude", "y": "longitude"}[name] if located else name
            s = getattr(sent, name)
            return Mismatch(seq, sent.command, label + (" (degE7)" if located else ""), s, g,
                            w if w != s else None)
    if not (_same(want.z, got.z, _ALT_TOL_M, relative=False) if located else _same(want.z, got.z, _PARAM_TOL)):
        return Mismatch(seq, sent.command, "altitude" if located else "z", sent.z, got.z,
                        want.z if want.z != sent.z else None)
    for i, (w, g, s) in enumerate(zip(_params(want), _params(got), _params(sent)), start=1):
        if not _same(w, g, _PARAM_TOL):
            return Mismatch(seq, sent.command, f"param{i}", s, g, w if not _same(w, s, _PARAM_TOL) else None)
    return None


def ignored_fields(item: MissionItem, storage: Storage) -> list[str]:
    """Fields of ``item`` the autopilot will not keep as sent (for a warning, not an error)."""
    kept = storage.kept_for(item.command)
    if kept is None:
        return []
    want = stored_form(item, storage)
    out = []
    for i, (w, s) in enumerate(zip(_params(want), _params(item)), start=1):
        # NaN is MAVLink's "unset": an autopilot dropping an unset param loses nothing.
        if not _same(w, _f32(s), _PARAM_TOL) and not (math.isnan(s) and kept.params[i - 1] == DROP):
            out.append(f"param{i}")
    return out
