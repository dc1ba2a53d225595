"""What every leaf shares: declared ports, blackboard keys, the tick's clock."""

from __future__ import annotations

from types import SimpleNamespace
from typing import ClassVar

import py_trees

from executive.ports import Port, bind

Status = py_trees.common.Status


class Leaf(py_trees.behaviour.Behaviour):
    """A mission leaf. Subclasses declare ``ports``, ``reads`` and ``writes``.

    ``self.p`` holds the bound parameters. Time is the snapshot's time
    (``self.now``), never the wall clock, so tests drive it with snapshots.
    """

    ports: ClassVar[tuple[Port, ...]] = ()
    reads: ClassVar[tuple[str, ...]] = ("telemetry",)
    writes: ClassVar[tuple[str, ...]] = ()

    def __init__(self, name: str | None = None, **params):
        super().__init__(name or type(self).__name__)
        self.p = SimpleNamespace(**bind(self.ports, params, type(self).__name__))
        self.bb = self.attach_blackboard_client(name=self.name)
        for key in self.reads:
            self.bb.register_key(key=key, access=py_trees.common.Access.READ)
        for key in self.writes:
            self.bb.register_key(key=key, access=py_trees.common.Access.WRITE)

    @property
    def telemetry(self):
        return self.bb.telemetry

    @property
    def vehicle(self):
        return self.bb.vehicle

    @property
    def now(self) -> float:
        return self.bb.telemetry.time
