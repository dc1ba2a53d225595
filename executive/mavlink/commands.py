"""The MAVLink command protocol: COMMAND_LONG answered by COMMAND_ACK.

A :class:`CommandRequest` is sent once, resent (with ``confirmation`` counted
up, as the protocol asks) when no COMMAND_ACK arrives in time, and ends with a
:class:`CommandResult`: the autopilot's MAV_RESULT, or the client's own
TIMEOUT, NOT_IN_CONTROL or CANCELLED. MAV_RESULT_IN_PROGRESS keeps it waiting.
"""

from __future__ import annotations

import enum
import logging
import threading
from typing import Any

from pymavlink.dialects.v20 import ardupilotmega as mavlink

from executive.mavlink.endpoint import Endpoint
from executive.mavlink.names import command_name

log = logging.getLogger("bt_exec.command")

IN_PROGRESS_EXTENSION_S = 3.0


class CommandResult(enum.IntEnum):
    """MAV_RESULT (the values COMMAND_ACK carries), then the client's own outcomes (negative)."""

    ACCEPTED = 0
    TEMPORARILY_REJECTED = 1
    DENIED = 2
    UNSUPPORTED = 3
    FAILED = 4
    IN_PROGRESS = 5
    CANCELLED = 6
    COMMAND_LONG_ONLY = 7
    COMMAND_INT_ONLY = 8
    COMMAND_UNSUPPORTED_MAV_FRAME = 9
    TIMEOUT = -1  # no COMMAND_ACK after every retry
    NOT_IN_CONTROL = -2  # never sent: the executive relinquished control
    CLIENT_CANCELLED = -3  # the behaviour that asked stopped waiting
    INTERNAL_ERROR = -4  # the executive's own code failed on an answer (logged); the command's outcome is unknown

    @classmethod
    def from_ack(cls, value: int) -> CommandResult:
        try:
            return cls(value)
        except ValueError:
            log.warning("COMMAND_ACK result %d is not a MAV_RESULT this executive knows: taken as FAILED", value)
            return cls.FAILED


class CommandRequest:
    """One COMMAND_LONG exchange. Poll ``result`` (None while pending).

    ``second_ack_s``: an ACCEPTED answer is only provisional for this long, and
    a second COMMAND_ACK for the same command in that time is the result. PX4
    answers MAV_CMD_DO_SET_MODE twice: ACCEPTED at once, then the real result
    (TEMPORARILY_REJECTED for a mode it cannot enter) about 10 ms later.
    """

    def __init__(self, endpoint: Endpoint, command: int, params: tuple[float, ...] = (),
                 timeout_s: float = 1.0, retries: int = 3, second_ack_s: float = 0.0) -> None:
        self._endpoint = endpoint
        self.command = command
        self.params = tuple(params) + (0.0,) * (7 - len(params))
        self.timeout_s = timeout_s
        self.retries = retries
        self.result: CommandResult | None = None
        self.progress: int | None = None
        self.detail = ""
        self.finished = False
        self.second_ack_s = second_ack_s
        self._provisional_until: float | None = None
        self._confirmation = 0
        self._deadline = 0.0
        self._lock = threading.Lock()

    @property
    def name(self) -> str:
        return command_name(self.command)

    @property
    def accepted(self) -> bool:
        return self.result is CommandResult.ACCEPTED

    def start(self, now: float) -> CommandRequest:
        self._deadline = now + self.timeout_s
        self._endpoint.add_handler(self)  # before sending: the ack may beat us back
        self._send()
        return self

    def _send(self) -> None:
        self._endpoint.send(self._endpoint.mav.command_long_encode(
            self._endpoint.target_system, self._endpoint.target_component, self.command,
            self._confirmation, *self.params))

    def cancel(self, now: float | None = None) -> None:
        with self._lock:
            if not self.finished:
                self.result = CommandResult.CLIENT_CANCELLED
            self.finished = True

    def abort(self, reason: str, now: float) -> None:
        with self._lock:
            if self.finished:
                return
            self.result = CommandResult.INTERNAL_ERROR
            self.detail = reason
            self.finished = True
        self._endpoint.notify()
        log.error("%s -> %s", self.name, reason)

    def on_message(self, msg: Any, now: float) -> None:
        if msg.get_type() != "COMMAND_ACK" or msg.command != self.command \
                or not self._endpoint.addressed_to_us(msg):
            return
        with self._lock:
            if self.finished:
                return
            if msg.result == mavlink.MAV_RESULT_IN_PROGRESS:
                self.progress = getattr(msg, "progress", None)
                self._deadline = now + IN_PROGRESS_EXTENSION_S
                return
            result = CommandResult.from_ack(msg.result)
            if result is CommandResult.ACCEPTED and self.second_ack_s > 0 and self._provisional_until is None:
                self._provisional_until = now + self.second_ack_s  # decided by on_timer, or a second ack
                return
            self.result = result
            self.finished = True
        self._endpoint.notify()
        log.info("%s -> %s", self.name, result.name if self.finished else "ACCEPTED (provisional)")

    def on_timer(self, now: float) -> None:
        with self._lock:
            if self.finished:
                return
            if self._provisional_until is not None:
                if now >= self._provisional_until:  # no second answer: the first stands
                    self.result = CommandResult.ACCEPTED
                    self.finished = True
                    self._endpoint.notify()
                return
            if now < self._deadline:
                return
            if self._confirmation >= self.retries:
                self.result = CommandResult.TIMEOUT
                self.finished = True
                log.warning("%s -> no COMMAND_ACK after %d tries", self.name, self._confirmation + 1)
                self._endpoint.notify()
                return
            self._confirmation += 1
            self._deadline = now + self.timeout_s
        self._send()
