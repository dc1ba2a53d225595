"""The MAVLink parameter protocol for one parameter: read it, and set it only where it is not right already.

PARAM_REQUEST_READ (by name) is answered with PARAM_VALUE. Where a value is wanted and the one held differs,
PARAM_SET follows, and the PARAM_VALUE the autopilot broadcasts after it confirms the write: the value it now
holds, which an autopilot that refuses a value (out of range, read-only) gives back unchanged. Each step is
resent on a timeout, up to ``retries`` times.

Integer parameters travel in PARAM_VALUE.param_value (a float) in one of two encodings (MAVLink parameter
protocol, "Parameter Encoding"): ArduPilot casts them to float (C cast); PX4 copies the integer's bytes into
the float (bytewise, MAV_PROTOCOL_CAPABILITY_PARAM_ENCODE_BYTEWISE). ``bytewise`` says which.
"""

from __future__ import annotations

import enum
import logging
import math
import struct
import threading
from typing import Any

from pymavlink.dialects.v20 import ardupilotmega as mavlink

from executive.mavlink.endpoint import Endpoint

log = logging.getLogger("bt_exec.parameters")

_INT_FORMATS = {
    mavlink.MAV_PARAM_TYPE_UINT8: "<B", mavlink.MAV_PARAM_TYPE_INT8: "<b",
    mavlink.MAV_PARAM_TYPE_UINT16: "<H", mavlink.MAV_PARAM_TYPE_INT16: "<h",
    mavlink.MAV_PARAM_TYPE_UINT32: "<I", mavlink.MAV_PARAM_TYPE_INT32: "<i",
}


class ParamResult(enum.Enum):
    UNCHANGED = "unchanged"  # it held the value wanted already (or only a read was asked): nothing written
    WRITTEN = "written"  # PARAM_SET, confirmed by its PARAM_VALUE
    REFUSED = "refused"  # PARAM_SET answered with another value: the autopilot kept its own
    TIMEOUT = "timeout"  # no PARAM_VALUE after every retry (no such parameter, or the link)
    NOT_IN_CONTROL = "not in control"
    CANCELLED = "cancelled"
    INTERNAL_ERROR = "internal error"

    def __str__(self) -> str:
        return self.value


def decode(value: float, param_type: int, bytewise: bool) -> float:
    """PARAM_VALUE.param_value as the number it stands for."""
    fmt = _INT_FORMATS.get(param_type)
    if fmt is None or not bytewise:
        return float(value)
    raw = struct.pack("<f", value)
    return float(struct.unpack(fmt, raw[:struct.calcsize(fmt)])[0])


def encode(value: float, param_type: int, bytewise: bool) -> float:
    """``value`` as PARAM_SET.param_value carries it for ``param_type``."""
    fmt = _INT_FORMATS.get(param_type)
    if fmt is None:
        return float(struct.unpack("<f", struct.pack("<f", value))[0])
    if not bytewise:
        return float(int(value))
    raw = struct.pack(fmt, int(value)).ljust(4, b"\0")
    return float(struct.unpack("<f", raw)[0])


def same(a: float, b: float, param_type: int) -> bool:
    if param_type in _INT_FORMATS:
        return int(a) == int(b)
    return math.isclose(a, b, rel_tol=1e-6, abs_tol=1e-6)


# Tries after the first. A radio losing 15 % each way loses one round trip in four, and a campaign's lossy-link
# PX4 once lost four in a row before arming (fleet seed 1, mission 3: its run ended on the ground); eight tries
# miss on such a link about once in 65,000. A name the autopilot does not have (ArduPilot answers nothing) is
# given up after eight timeouts: parameters are read and set on the ground, before arming.
RETRIES = 7


class ParameterRequest:
    """Read ``name`` and, with ``value``, make it that: poll ``result`` (None while pending).

    ``before`` is the value it held, ``value_now`` the one it holds at the end (both decoded numbers).
    """

    def __init__(self, endpoint: Endpoint, name: str, value: float | None = None, *, bytewise: bool = False,
                 timeout_s: float = 1.0, retries: int = RETRIES) -> None:
        self._endpoint = endpoint
        self.name = name
        self.wanted = value
        self.bytewise = bytewise
        self.timeout_s = timeout_s
        self.retries = retries
        self.result: ParamResult | None = None
        self.before: float | None = None
        self.value_now: float | None = None
        self.param_type: int | None = None
        self.finished = False
        self._writing = False
        self._tries = 0
        self._deadline = 0.0
        self._lock = threading.Lock()

    def start(self, now: float) -> ParameterRequest:
        self._deadline = now + self.timeout_s
        self._endpoint.add_handler(self)  # before sending: the answer may beat us back
        self._send()
        return self

    def _send(self) -> None:
        ts, tc = self._endpoint.target_system, self._endpoint.target_component
        if self._writing:
            assert self.wanted is not None and self.param_type is not None
            self._endpoint.send(self._endpoint.mav.param_set_encode(
                ts, tc, self.name.encode(), encode(self.wanted, self.param_type, self.bytewise), self.param_type))
        else:
            self._endpoint.send(self._endpoint.mav.param_request_read_encode(ts, tc, self.name.encode(), -1))

    def cancel(self, now: float | None = None) -> None:
        with self._lock:
            if not self.finished:
                self.result = ParamResult.CANCELLED
            self.finished = True

    def abort(self, reason: str, now: float) -> None:
        with self._lock:
            if self.finished:
                return
            self.result = ParamResult.INTERNAL_ERROR
            self.finished = True
        self._endpoint.notify()
        log.error("%s -> %s", self.name, reason)

    def on_message(self, msg: Any, now: float) -> None:
        if msg.get_type() != "PARAM_VALUE":
            return
        name = msg.param_id.decode() if isinstance(msg.param_id, bytes) else msg.param_id
        if name.rstrip("\0") != self.name:
            return
        with self._lock:
            if self.finished:
                return
            self.param_type = msg.param_type
            held = decode(msg.param_value, msg.param_type, self.bytewise)
            self.value_now = held
            if not self._writing:
                self.before = held
                if self.wanted is not None and not same(held, self.wanted, msg.param_type):
                    self._writing = True
                    self._tries = 0
                    self._deadline = now + self.timeout_s
                    self._send()
                    return
                self._end(ParamResult.UNCHANGED)
            else:
                assert self.wanted is not None
                self._end(ParamResult.WRITTEN if same(held, self.wanted, msg.param_type) else ParamResult.REFUSED)
        self._endpoint.notify()

    def _end(self, result: ParamResult) -> None:
        self.result = result
        self.finished = True
        if result is ParamResult.WRITTEN:
            log.info("parameter %s: %g -> %g", self.name, self.before, self.value_now)
        elif result is ParamResult.REFUSED:
            log.warning("parameter %s: set to %g refused, it holds %g", self.name, self.wanted, self.value_now)

    def on_timer(self, now: float) -> None:
        with self._lock:
            if self.finished or now < self._deadline:
                return
            if self._tries >= self.retries:
                self.result = ParamResult.TIMEOUT
                self.finished = True
            else:
                self._tries += 1
                self._deadline = now + self.timeout_s
                self._send()
                return
        self._endpoint.notify()
        log.warning("parameter %s: no PARAM_VALUE after %d tries", self.name, self.retries + 1)
