"""What every leaf shares: declared ports, blackboard keys, the vehicle, the tick's clock."""

from __future__ import annotations

from types import SimpleNamespace
from typing import TYPE_CHECKING, Any, ClassVar, Protocol

import py_trees

from executive.schema.ports import Port, bind, key_ports
from executive.tree.registry import LeafRole

if TYPE_CHECKING:
    from executive.mavlink.snapshot import Snapshot
    from executive.vehicle.interface import VehicleInterface

Status = py_trees.common.Status


class Cancellable(Protocol):
    def cancel(self) -> None: ...


_ACCESS = {"read": py_trees.common.Access.READ, "write": py_trees.common.Access.WRITE,
           "update": py_trees.common.Access.WRITE}


class Leaf(py_trees.behaviour.Behaviour):
    """A mission leaf. Subclasses declare ``ports`` and, if they command, ``acts``.

    ``self.p`` holds the bound parameters. Key ports (``reads``/``writes``/
    ``updates`` in :mod:`executive.schema.ports`) are registered with py_trees under
    the port's name and remapped to the key the tree gave, so ``self.bb.plan``
    is ``/mission_plan`` unless the tree says otherwise; ``self.registered("plan")``
    reads the same at a fraction of the cost, for a leaf ticked every tick. Every
    leaf reads ``telemetry``. A leaf that ``acts`` gets the vehicle interface from
    ``setup(vehicle=...)`` (py_trees' ``BehaviourTree.setup(**kwargs)``).
    Time is the snapshot's time (``self.now``), never the wall clock, so tests
    drive it with snapshots.
    """

    ports: ClassVar[tuple[Port, ...]] = ()
    acts: ClassVar[bool] = False
    roles: ClassVar[tuple[LeafRole, ...]] = ()  # what the executive finds this leaf for (executive.tree.registry)

    def __init__(self, name: str | None = None, **params: Any) -> None:
        super().__init__(name or type(self).__name__)
        self.p = SimpleNamespace(**bind(self.ports, params, type(self).__name__))
        self.bb = self.attach_blackboard_client(name=self.name)
        self.bb.register_key(key="telemetry", access=py_trees.common.Access.READ)
        self._resolved = {"telemetry": self.bb.remappings["/telemetry"]}  # registered(): name -> storage key
        for port in key_ports(self.ports):
            self.bb.register_key(key=port.name, access=_ACCESS[port.access],
                                 remap_to="/" + getattr(self.p, port.name))
            self._resolved[port.name] = self.bb.remappings["/" + port.name]
        self._vehicle: VehicleInterface | None = None
        # Requests to cancel if the tree halts this leaf (anything with cancel()).
        self.cancel_on_halt: list[Cancellable] = []

    @classmethod
    def declared_keys(cls) -> tuple[tuple[str, ...], tuple[str, ...]]:
        """(keys read, keys written) under their default names, as the ports declare them."""
        keys = key_ports(cls.ports)
        reads = ("telemetry",) + tuple(p.default for p in keys if p.access in ("read", "update"))
        return reads, tuple(p.default for p in keys if p.access in ("write", "update"))

    def setup(self, **kwargs: Any) -> None:
        if self.acts:
            vehicle = kwargs.get("vehicle")
            if vehicle is None:
                raise TypeError(f"{self.name} commands the vehicle: setup() needs vehicle=")
            self._vehicle = vehicle

    @property
    def telemetry(self) -> Snapshot:
        snapshot: Snapshot = self.registered("telemetry")
        return snapshot

    def registered(self, name: str) -> Any:
        """``getattr(self.bb, name)``. For the keys ``__init__`` registered (``telemetry``, the key ports: those in
        ``_resolved``), less the client's name resolution and access check on each read: they cannot fail for
        such a key, and cost more than the rest of a condition's tick. KeyError if nothing wrote it. With
        py_trees' activity stream on, the client reads it, so that the stream records the read."""
        key = self._resolved.get(name)
        if key is None or py_trees.blackboard.Blackboard.activity_stream is not None:
            return getattr(self.bb, name)
        return py_trees.blackboard.Blackboard.storage[key]

    @property
    def vehicle(self) -> VehicleInterface:
        if self._vehicle is None:
            raise RuntimeError(f"{self.name} has no vehicle: it was not set up, or it does not act")
        return self._vehicle

    def optional(self, port: str) -> Any:
        """What an optional read port's key holds, or None where nothing has written it."""
        try:
            return self.registered(port)
        except KeyError:
            return None

    @property
    def now(self) -> float:
        return self.telemetry.time

    def terminate(self, new_status: Status) -> None:
        """Halted (INVALID: a higher-priority branch took over, or the run stopped): cancel what is under way."""
        if new_status == Status.INVALID:
            for handle in self.cancel_on_halt:
                handle.cancel()

    def timed_out(self, started: float, timeout_s: float, what: str) -> bool:
        """True (with the feedback said) once ``timeout_s`` (0: never) has passed since ``started``."""
        if timeout_s and self.now - started > timeout_s:
            self.feedback_message = f"{what} after {timeout_s:g} s"
            return True
        return False
