"""The leaves' outputs the executive itself reads (the summary, the flight log, the onboard API), each found by
the role its leaf's port declares (executive.schema.ports.Output), through the tree's remapping.

``UploadMission: {report: upload_high}`` writes the upload's report to ``upload_high``; a plugin's monitor whose
port writes ``survey_progress`` with ``role=Output.PROGRESS`` is the flight's progress: both are read there.
"""

from __future__ import annotations

from typing import Any

import py_trees

from executive.schema.ports import Output, key_ports
from executive.tree import blackboard

# What the flight log records and the runner's views (the live view, the onboard API) see at each tick, by name:
# the leaves' outputs by role, and ``emergency``, the runner's own key (the emergency branches that fired).
LOGGED = (Output.TRANSFER_PROGRESS, Output.PROGRESS, "emergency", Output.ROUTE, Output.MISSION_PLAN,
          Output.MISSION_CHANGES)


_BY_NAME = {role.value: role for role in Output}


def output_keys(root: py_trees.behaviour.Behaviour) -> dict[Output, tuple[str, ...]]:
    """For each role a leaf of the built tree writes, the keys its leaves write it under, in tree order: from each
    leaf's declared key ports and py_trees' own remapping of its blackboard client."""
    out: dict[Output, list[str]] = {}
    for node in root.iterate():
        for port in key_ports(getattr(type(node), "ports", ())):
            # A port that declares no role is taken for the role its default key is named after (a plugin's
            # writes("report", "upload") from before roles were declared).
            role = port.role or _BY_NAME.get(port.default)
            if port.access == "read" or role is None:
                continue
            for client in getattr(node, "blackboards", ()):
                key = client.remappings.get("/" + port.name)
                if key is not None and key.lstrip("/") not in out.get(role, []):
                    out.setdefault(role, []).append(key.lstrip("/"))
    return {role: tuple(keys) for role, keys in out.items()}


class Outputs:
    """What the leaves of ``root`` wrote, by role: under the tree's own keys, the latest stage in tree order that
    wrote one. A role no leaf declares is read under its own name (a py_trees behaviour without ports)."""

    def __init__(self, root: py_trees.behaviour.Behaviour) -> None:
        self._keys = output_keys(root)
        # logged()'s names and, for each, the blackboard's keys it reads, latest stage first (it runs each tick).
        self._logged = tuple((str(name), tuple("/" + k for k in reversed(self.keys(name))) if isinstance(name, Output)
                              else ("/" + name,)) for name in LOGGED)

    def keys(self, role: Output) -> tuple[str, ...]:
        return self._keys.get(role, (role.value,))

    def get(self, role: Output) -> Any:
        for key in reversed(self.keys(role)):
            value = blackboard.read(key)
            if value is not None:
                return value
        return None

    def logged(self) -> dict[str, Any]:
        """The outputs the flight log and the views see, by their names in the log (LOGGED)."""
        storage = py_trees.blackboard.Blackboard.storage
        out: dict[str, Any] = {}
        for name, keys in self._logged:
            value = None
            for key in keys:
                value = storage.get(key)
                if value is not None:
                    break
            out[name] = value
        return out
