"""A fleet mission's world: its fleet file, each vehicle's simulator personality and faults, and the fleet's own
faults (FLEET34: the shapes every fleet target codes against; the fleet campaign draws them)."""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import yaml

FLEET_FILE = "fleet.yaml"
FLEET_FAULTS = ("executive_killed", "api_silent", "coordinator_restart")


@dataclass(frozen=True)
class FleetFault:
    """A fault of the fleet's, beyond each vehicle's simulator faults: ``executive_killed`` (its executive stops
    dead, as kill -9: no more ticks, API silent, link silent), ``api_silent`` (its API stops answering for
    ``duration_s``; the executive flies on), ``coordinator_restart`` (the coordinator is stopped dead and a new one
    attaches to the run folder ``duration_s`` later)."""

    kind: str
    at_s: float  # simulated seconds from the fleet's release
    vehicle: str | None  # the vehicle's name (None for coordinator_restart)
    duration_s: float = 0.0


@dataclass(frozen=True)
class FleetWorld:
    campaign_seed: int
    number: int  # the mission's number in the campaign
    fleet_document: dict[str, Any]  # a whole fleet file as loaded YAML; its mission: an absolute path
    personalities: dict[str, str] = field(default_factory=dict)  # vehicle name -> "ardupilot" | "px4"
    sim_faults: dict[str, list[str]] = field(default_factory=dict)  # vehicle name -> `KIND:VALUE[@T]` each
    fleet_faults: list[FleetFault] = field(default_factory=list)

    def write(self, folder: Path) -> Path:
        """The fleet file, ``folder/fleet.yaml``."""
        folder.mkdir(parents=True, exist_ok=True)
        path = folder / FLEET_FILE
        path.write_text(yaml.safe_dump(self.fleet_document, sort_keys=False), encoding="utf-8")
        return path
