"""What a protocol exchange (a command, a mission transfer) sees of the link, and what the link sees of one.

As MAVSDK's work items get a sender, a message handler and a timeout handler rather than the whole system, an
exchange gets an :class:`Endpoint`: pymavlink's encoder, a way to send, whom it talks to, a way to be driven by
the reader thread, and a bell that wakes the tree when it ends. :class:`~executive.mavlink.link.MavlinkLink` is
one; a test's fake is another.
"""

from __future__ import annotations

from typing import Any, Protocol


class ProtocolHandler(Protocol):
    """A protocol exchange driven by the reader thread: every message and timer tick until ``finished``.

    ``abort`` ends the exchange with a result that says ``reason``: the reader calls it when ``on_message`` or
    ``on_timer`` raised, so a handler's bug ends that exchange only, never the link.
    """

    finished: bool

    def on_message(self, msg: Any, now: float) -> None: ...

    def on_timer(self, now: float) -> None: ...

    def abort(self, reason: str, now: float) -> None: ...


class Endpoint(Protocol):
    """The link as an exchange sees it."""

    @property
    def mav(self) -> Any:
        """pymavlink's encoder (``mav.command_long_encode(...)``)."""

    @property
    def target_system(self) -> int | None: ...

    @property
    def target_component(self) -> int | None: ...

    def send(self, msg: Any) -> None: ...

    def addressed_to_us(self, msg: Any) -> bool:
        """A reply meant for us, not for another ground station on the same link."""

    def add_handler(self, handler: ProtocolHandler) -> None:
        """Drive ``handler`` from the reader thread until it is finished."""

    def notify(self) -> None:
        """An exchange ended: wake the tree now, not at the next tick."""
