"""EmergencyCondition: the branch name, the fired check and the latch every emergency shares.

An emergency that fired stays fired for the rest of the run: its branch name
is appended to the ``emergency`` key, and the mission branch never resumes.
Conditions do not fire once the vehicle has flown and is disarmed again: on
the ground after landing nothing is commanded.
"""

from __future__ import annotations

import logging
from typing import TYPE_CHECKING, Any, ClassVar

import py_trees

from behaviours.base import Leaf
from executive.tree.blackboard import Emergency

if TYPE_CHECKING:
    from executive.mavlink.snapshot import Snapshot

log = logging.getLogger("bt_exec.emergency")


class EmergencyCondition(Leaf):
    """A condition leaf for one emergency ``branch``: SUCCESS once it fired, FAILURE otherwise.

    Writes ``emergency`` and ``emergency_detail`` (fixed keys: the runner
    reads them). The guard over it in a tree takes the branch's name.
    """

    branch: ClassVar[Emergency]

    def __init__(self, name: str | None = None, **params: Any) -> None:
        super().__init__(name, **params)
        for key in ("emergency", "emergency_detail"):
            self.bb.register_key(key=key, access=py_trees.common.Access.WRITE)
        self._flown = False
        self._branch = self.branch.value  # read every tick: Enum.value is a descriptor call
        self._resolved["emergency"] = self.bb.remappings["/emergency"]

    @classmethod
    def declared_keys(cls) -> tuple[tuple[str, ...], tuple[str, ...]]:
        reads, writes = super().declared_keys()
        return reads + ("emergency",), writes + ("emergency", "emergency_detail")

    @property
    def fired(self) -> bool:
        return self._branch in (self.registered("emergency") or ())

    def latch(self, reason: str) -> None:
        if self.fired:
            return
        self.bb.emergency = tuple(self.bb.emergency or ()) + (self.branch,)
        detail = dict(self.bb.emergency_detail or {})
        detail[self.branch.value] = reason
        self.bb.emergency_detail = detail
        log.warning("EMERGENCY %s: %s", self.branch.value, reason)

    def post_flight(self, t: Snapshot) -> bool:
        """The vehicle has flown in this run and is disarmed again."""
        if t.armed and not t.on_ground:
            self._flown = True
        return self._flown and not t.armed
