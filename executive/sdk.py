"""What a leaf author imports: one module, ``from executive.sdk import ...``.

A leaf is a :class:`Leaf` with ``ports`` (:class:`Port` parameters and the :func:`reads`, :func:`writes` and
:func:`updates` keys it uses on the blackboard), and an ``update()`` that returns a :class:`Status`. It reads the
tick's :class:`Snapshot` (``self.telemetry``) and acts through ``self.vehicle``, a :class:`VehicleInterface`:
its commands answer a :class:`CommandHandle` (a :class:`CommandResult`), its transfers a :class:`TransferHandle`
(a :class:`TransferResult`), its parameter requests a :class:`ParameterHandle` (a :class:`ParamResult`).
:class:`RetriedCommand` asks again while the autopilot refuses (:class:`Step` says where it is). The leaf's unit
tests tick it on a :class:`Board` with a :class:`FakeVehicle` and :func:`flying` or :func:`snapshot` telemetry.

A plugin registers its leaves through the ``bt_exec.leaves`` entry point (``examples/payload`` is one). Every
name here is kept from one release to the next; the modules behind them are the executive's own and may move.
"""

from __future__ import annotations

from typing import TYPE_CHECKING, Any

from behaviours.base import Leaf, Status
from behaviours.command_retry import RetriedCommand, Step
from executive.autopilots.identity import Autopilot
from executive.autopilots.modes import ModeRoles
from executive.mavlink.commands import CommandResult
from executive.mavlink.mission_items import MissionItem
from executive.schema.ports import Output, Port, PortError, reads, updates, writes
from executive.tree.registry import LeafRole
from executive.tree.runner_keys import Emergency

if TYPE_CHECKING:
    from executive.mavlink.mission_transfer import TransferKind, TransferResult
    from executive.mavlink.parameters import ParamResult
    from executive.mavlink.snapshot import Snapshot
    from executive.tree.testing import (
        ACCEPTED,
        DENIED,
        FAILED,
        HOME,
        RELINQUISHED,
        TEMP_REJECTED,
        TIMEOUT,
        Board,
        FakeParameter,
        FakeRequest,
        FakeTransfer,
        FakeVehicle,
        flying,
        snapshot,
    )
    from executive.vehicle.interface import (
        CommandHandle,
        ParameterHandle,
        RefusedParameter,
        RefusedRequest,
        TransferHandle,
        VehicleInterface,
    )

# Imported on first use, as a plugin's leaves load with every start-up: the testing fakes (its tests only in tests),
# and the vehicle interface's names and the results it answers (what a leaf's annotations name; its own import of
# one of them loads them).
_LATER = {"CommandHandle": "executive.vehicle.interface", "ParameterHandle": "executive.vehicle.interface",
          "RefusedParameter": "executive.vehicle.interface", "RefusedRequest": "executive.vehicle.interface",
          "TransferHandle": "executive.vehicle.interface", "VehicleInterface": "executive.vehicle.interface",
          "TransferKind": "executive.mavlink.mission_transfer", "TransferResult": "executive.mavlink.mission_transfer",
          "ParamResult": "executive.mavlink.parameters", "Snapshot": "executive.mavlink.snapshot"}
_TESTING = frozenset(("ACCEPTED", "DENIED", "FAILED", "HOME", "RELINQUISHED", "TEMP_REJECTED", "TIMEOUT", "Board",
                      "FakeParameter", "FakeRequest", "FakeTransfer", "FakeVehicle", "flying", "snapshot"))

__all__ = [
    # a leaf
    "Leaf", "Status", "Port", "PortError", "reads", "writes", "updates", "Output", "LeafRole", "Emergency",
    # what it reads
    "Snapshot", "Autopilot", "ModeRoles",
    # how it acts
    "VehicleInterface", "CommandHandle", "TransferHandle", "ParameterHandle", "RefusedRequest", "RefusedParameter",
    "CommandResult", "TransferResult", "TransferKind", "ParamResult", "MissionItem", "RetriedCommand", "Step",
    # its tests
    "Board", "FakeVehicle", "FakeRequest", "FakeTransfer", "FakeParameter", "flying", "snapshot", "HOME",
    "ACCEPTED", "FAILED", "TEMP_REJECTED", "DENIED", "TIMEOUT", "RELINQUISHED",
]


def __getattr__(name: str) -> Any:
    if name in _TESTING:
        from executive.tree import testing
        return getattr(testing, name)
    if name in _LATER:  # Snapshot: 49 fields, its dataclass built when a leaf's module or the runner first needs it
        import importlib
        return getattr(importlib.import_module(_LATER[name]), name)
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
