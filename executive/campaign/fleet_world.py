"""A fleet campaign's world: one fleet mission's fleet file, each vehicle's simulator faults and the fleet's own
faults (issue 34). Every target of a fleet campaign flies one of these into a run folder (the stepped clock, the
simulators as processes, SITL)."""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import yaml

FLEET_FAULT_KINDS = ("executive_killed", "api_silent", "coordinator_restart")


@dataclass(frozen=True)
class FleetFault:
    """A fault of the fleet's, beyond each vehicle's simulator faults.

    ``executive_killed``: the vehicle's executive stops dead, as kill -9 (no more ticks, API silent, link silent);
    ``api_silent``: its API stops answering for ``duration_s``; ``coordinator_restart``: the coordinator is
    stopped dead and a new one attaches to the run folder ``duration_s`` later (``vehicle`` None). ``at_s``:
    simulated seconds from the fleet's release."""

    kind: str
    at_s: float
    vehicle: str | None
    duration_s: float = 0.0


@dataclass(frozen=True)
class FleetWorld:
    """One fleet mission of a campaign: ``fleet_document`` is a whole fleet file as loaded YAML (its ``mission:``
    an absolute path), ``personalities`` each vehicle's "ardupilot" or "px4", ``sim_faults`` each vehicle's
    simulator faults (``KIND:VALUE[@T]``), ``fleet_faults`` the fleet's."""

    campaign_seed: int
    number: int
    fleet_document: dict[str, Any]
    personalities: dict[str, str]
    sim_faults: dict[str, list[str]] = field(default_factory=dict)
    fleet_faults: list[FleetFault] = field(default_factory=list)

    def write(self, folder: Path) -> Path:
        """``fleet.yaml`` in ``folder``: the fleet file (its mission and work referenced by absolute path)."""
        folder.mkdir(parents=True, exist_ok=True)
        path = folder / "fleet.yaml"
        path.write_text(yaml.safe_dump(self.fleet_document, sort_keys=False))
        return path
