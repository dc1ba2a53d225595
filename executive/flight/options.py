"""What a flight is given besides its mission: the options of ``bt-exec run``, typed and checked."""

from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING, Any

if TYPE_CHECKING:
    from executive.api.fields import Bind


@dataclass(frozen=True)
class ApiOptions:
    """Where the onboard API listens for this flight, and its token (None: loopback, reads only)."""

    given: str  # as the command line named it (``--api HOST:PORT``), for what is said about it
    bind: Bind
    token: str | None = None
    tls: Any = None  # an ssl.SSLContext: the API over TLS (--api-cert, --api-key)


@dataclass(frozen=True)
class FlightOptions:
    """A flight's options. Each None or default leaves the mission's own value (its connection, its tick rate)."""

    connect: str | None = None  # a pymavlink connection string over the mission's
    baud: int | None = None
    tick_hz: float | None = None
    log: str | None = None  # the flight log: FILE.jsonl or DIR/, ``{time}`` the start time
    tlog: str | None = None  # the telemetry log, named as ``log`` is
    signing_key: bytes | None = None  # MAVLink 2 signing's 32-byte key
    resume: str | None = None  # a flight log: fly only the PoIs its flight did not reach
    api: ApiOptions | None = None
    watch: bool = False  # the live view on stdout (when it is a terminal)
    verbose: bool = False  # with ``watch``: stderr keeps its INFO lines
    time_limit_s: float | None = None  # stop (as SIGTERM would) after this much of the flight's clock
    clock_scale: float = 1.0  # the flight's seconds per second of the runner's clock (a simulator's speed-up)
    stop_on_signals: bool = False  # SIGINT/SIGTERM stop the flight (only a process's main thread may say so)
