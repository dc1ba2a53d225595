"""py_trees' tick and stop without the debug lines it formats on every call, for a campaign's flights.

py_trees formats a debug message at each ``Behaviour.tick`` and ``stop`` (statuses and all) before its logger
drops it (bt-exec never sets py_trees' logging to DEBUG), and a leaf's tick lists ``Status`` to check the status
its update returned. On a campaign's flights that is about an eighth of the CPU. :func:`install` puts in their
place py_trees' own ``Behaviour.tick`` and ``Behaviour.stop`` less those debug lines (the statuses, the calls to
initialise/update/terminate, their order and the invalid-status error are py_trees'), and a ``Status`` that
formats its text from a table. It installs only over the very functions it was written from (py_trees 2.6.0's, by
their source), and only while py_trees logs above DEBUG; anything else leaves py_trees as it is.
"""

from __future__ import annotations

import enum
import hashlib
import inspect
import typing

from py_trees import behaviour, common
from py_trees import logging as pt_logging

# sha256 (first 16 hex digits) of the source of the py_trees 2.6.0 Behaviour.tick and .stop these replace.
KNOWN_SOURCES = {
    "tick": "82a7eb027f306103",
    "stop": "5865c729bd794ece",
}
_STATUSES = tuple(common.Status)  # what `list(common.Status)` gives py_trees' tick, as a tuple made once
_TEXT = {status: str(status) for status in common.Status}
_installed = False


def _tick(self: behaviour.Behaviour) -> typing.Iterator[behaviour.Behaviour]:
    if self.status != common.Status.RUNNING:
        self.initialise()
    new_status = self.update()
    if new_status not in _STATUSES:
        self.logger.error(f"A behaviour returned an invalid status, setting to INVALID [{new_status}][{self.name}]")
        new_status = common.Status.INVALID
    if new_status != common.Status.RUNNING:
        self.stop(new_status)
    self.status = new_status
    yield self


def _stop(self: behaviour.Behaviour, new_status: common.Status) -> None:
    self.terminate(new_status)
    self.status = new_status
    self.iterator = self.tick()


def _format(self: common.Status, format_spec: str) -> str:
    return _TEXT[self].__format__(format_spec)  # Enum.__format__: str.__format__(str(self), format_spec)


def _digest(function: typing.Any) -> str:
    return hashlib.sha256(inspect.getsource(function).encode()).hexdigest()[:16]


def installable() -> str | None:
    """Why :func:`install` would leave py_trees as it is, or None."""
    if pt_logging.level == pt_logging.Level.DEBUG:
        return "py_trees logs at DEBUG"
    for name, digest in KNOWN_SOURCES.items():
        try:
            found = _digest(getattr(behaviour.Behaviour, name))
        except (OSError, TypeError):
            return f"no source of py_trees' Behaviour.{name}"
        if found != digest:
            return f"py_trees' Behaviour.{name} is not the one these were written from ({found})"
    status = common.Status
    if status.__format__ is not enum.Enum.__format__ or status.__str__ is not enum.Enum.__str__:
        return "py_trees' Status formats itself"
    return None


def install() -> bool:
    """The quiet tick and stop in place (once a process); whether they are."""
    global _installed
    if _installed:
        return True
    if installable() is not None:
        return False
    behaviour.Behaviour.tick = _tick  # type: ignore[method-assign]
    behaviour.Behaviour.stop = _stop  # type: ignore[method-assign]
    common.Status.__format__ = _format  # type: ignore[method-assign,assignment]
    _installed = True
    return True
