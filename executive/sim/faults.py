"""Fault specs: ``KIND:VALUE[@T]``, T in simulated seconds, which start at the ground station's first message, or
``armed+S``: S simulated seconds after the vehicle first arms (however long its executive took to get there)."""

from __future__ import annotations

from dataclasses import dataclass, replace
from typing import Any

from pymavlink.dialects.v20 import ardupilotmega as mavlink2

FAULT_HELP = """\
faults (--fault KIND:VALUE[@T], repeatable; T is simulated seconds, which
start at the ground station's first message, or armed+S: S simulated seconds
after the vehicle first arms, e.g. battery:20@armed+60):
  loss:P           drop each message with probability P, both directions
  loss-in:P        drop each message to the autopilot with probability P
  loss-out:P       drop each message from the autopilot with probability P
  outage:D@T       the link is silent both ways for D wall-clock seconds from T
  battery:PCT@T    the remaining charge falls to PCT % at T (voltage follows)
  gps:lost@T       GPS fix lost at T: fix_type 1, arming and position modes refused
  nack:RESULT      answer the next upload with that MAV_MISSION_RESULT
                   (no_space, invalid_sequence, denied, error, unsupported_frame, ...)
  dup:P            send each mission request twice with probability P
  disorder:P       with probability P, ask for an item already received again before asking for the next
                   (mission requests out of order; the answer to it is taken without complaint)
  late:P           hold back each COMMAND_ACK with probability P for 0.3-3 s: often past the sender's
                   timeout, so that it resends, and the first answer may be taken for a later command's
  garbage:P        a noisy serial line: each message from the autopilot is, with probability P, preceded
                   by 1-40 random bytes or sent with one bit flipped (then lost: its CRC fails)
  mode:NAME@T      the RC pilot switches to mode NAME (LOITER, STABILIZE, ...) at T
  push:M[/B]@T     a gust (or a GPS glitch) moves the vehicle M metres at T, towards bearing B
                   (degrees from north; east, 90, without one)
  mission:N@T      another ground station, on the autopilot's other link, uploads a mission of its own
                   (N waypoints and RTL) at T and sets its item 1, as QGroundControl does
  reboot:S@T       the autopilot restarts at T, silent for S wall-clock seconds: disarmed, no position until
                   its EKF has one again, the streams asked for forgotten, the battery monitor counting from
                   zero; the mission and parameters kept. In the air its motors stop: it falls where it is
  ack:CMD=RESULT   answer the next COMMAND_LONG of MAV_CMD CMD (COMPONENT_ARM_DISARM, DO_SET_MODE, ... or its
                   number) with COMMAND_ACK result RESULT (a MAV_RESULT name or any number 0-255, one this
                   dialect does not define too), without acting on it; repeat the fault for more answers
"""

KINDS = ("loss", "loss-in", "loss-out", "outage", "battery", "gps", "nack", "dup", "disorder", "late", "mode", "push",
         "garbage", "ack", "reboot", "mission")
PROBABILITIES = ("loss", "loss-in", "loss-out", "dup", "disorder", "late", "garbage")


class FaultError(ValueError):
    pass


@dataclass(frozen=True)
class Fault:
    kind: str
    value: Any  # a probability, seconds, a percentage, a mode name or a MAV_MISSION_RESULT
    at: float | None = None
    after_arming: bool = False  # ``at`` counts from the vehicle's first arming (``@armed+S``), not from the start


ARMED = "armed+"


def _prob(kind: str, text: str) -> float:
    try:
        p = float(text)
    except ValueError:
        raise FaultError(f"{kind}: {text!r} is not a probability (0..1)") from None
    if not 0.0 <= p <= 1.0:
        raise FaultError(f"{kind}: probability {p} is outside 0..1")
    return p


def parse_fault(spec: str) -> Fault:
    if ":" not in spec:
        raise FaultError(f"fault {spec!r}: expected KIND:VALUE[@T] with KIND one of {', '.join(KINDS)}")
    kind, rest = spec.split(":", 1)
    at, after_arming = None, False
    if "@" in rest:
        rest, t = rest.rsplit("@", 1)
        after_arming = t.strip().startswith(ARMED)
        number = t.strip().removeprefix(ARMED)
        try:
            at = float(number)
        except ValueError:
            raise FaultError(f"fault {spec!r}: time {t!r} is not a number of seconds, or armed+S (S seconds "
                             f"after the first arming)") from None
        if at < 0:
            raise FaultError(f"fault {spec!r}: time {t!r} is before the start; expected T >= 0 or armed+S")
    if at is not None and kind in (*PROBABILITIES, "nack", "ack"):
        raise FaultError(f"fault {spec!r}: {kind} applies from the start and takes no @T")
    fault = _fault(spec, kind, rest, at)
    return replace(fault, after_arming=True) if after_arming and fault.at is not None else fault


def _fault(spec: str, kind: str, rest: str, at: float | None) -> Fault:
    if kind in PROBABILITIES:
        return Fault(kind, _prob(kind, rest))
    if kind in ("outage", "reboot"):
        if at is None:
            raise FaultError(f"fault {spec!r}: {kind} needs a start time, {kind}:S@T")
        try:
            return Fault(kind, float(rest), at)
        except ValueError:
            raise FaultError(f"fault {spec!r}: duration {rest!r} is not a number of seconds") from None
    if kind == "battery":
        try:
            pct = float(rest)
        except ValueError:
            raise FaultError(f"fault {spec!r}: {rest!r} is not a percentage") from None
        return Fault(kind, max(0.0, min(100.0, pct)), at or 0.0)
    if kind == "gps":
        if rest != "lost":
            raise FaultError(f"fault {spec!r}: expected gps:lost@T")
        return Fault(kind, rest, at or 0.0)
    if kind == "nack":
        name = "MAV_MISSION_" + rest.upper()
        if not hasattr(mavlink2, name):
            raise FaultError(f"fault {spec!r}: unknown MAV_MISSION_RESULT {rest!r}")
        return Fault(kind, getattr(mavlink2, name))
    if kind == "mode":
        from executive.sim.px4 import FLOWN_AS, NOT_AVAILABLE
        from executive.sim.vehicle_model import MODES
        known = sorted(set(MODES) | set(FLOWN_AS) | set(NOT_AVAILABLE))
        if rest.upper() not in known:
            raise FaultError(f"fault {spec!r}: unknown mode {rest!r}; expected one of {', '.join(known)}")
        return Fault(kind, rest.upper(), at or 0.0)
    if kind == "mission":
        if at is None or not rest.isdigit() or not 1 <= int(rest) <= 50:
            raise FaultError(f"fault {spec!r}: expected mission:N@T, N waypoints (1-50) uploaded at T seconds")
        return Fault(kind, int(rest), at)
    if kind == "push":
        metres, sep, bearing = rest.partition("/")
        try:
            value = (float(metres), float(bearing) % 360.0 if sep else 90.0)
        except ValueError:
            raise FaultError(f"fault {spec!r}: expected push:M[/BEARING]@T, M metres and BEARING degrees from "
                             f"north (90, east, without one)") from None
        return Fault(kind, value, at or 0.0)
    if kind == "ack":
        return Fault(kind, _odd_ack(spec, rest))
    raise FaultError(f"fault {spec!r}: unknown kind {kind!r}; expected one of {', '.join(KINDS)}")


def _odd_ack(spec: str, rest: str) -> tuple[int, int]:
    """``COMPONENT_ARM_DISARM=42`` -> (400, 42)."""
    command, sep, result = rest.partition("=")
    if not sep:
        raise FaultError(f"fault {spec!r}: expected ack:CMD=RESULT, e.g. ack:COMPONENT_ARM_DISARM=42")

    def number(text: str, prefix: str, what: str, top: int) -> int:
        if text.isdigit() and int(text) <= top:
            return int(text)
        value = getattr(mavlink2, prefix + text.upper().removeprefix(prefix), None)
        if not isinstance(value, int):
            raise FaultError(f"fault {spec!r}: {text!r} is not a {what} name or a number 0-{top}")
        return value

    return number(command, "MAV_CMD_", "MAV_CMD", 65535), number(result, "MAV_RESULT_", "MAV_RESULT", 255)
