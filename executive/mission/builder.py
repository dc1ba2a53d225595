"""PoIs + parameters + the autopilot -> the mission items to upload.

A pure function, used by the ``BuildMission`` leaf and by ``bt-exec upload``.
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

from pymavlink.dialects.v20 import ardupilotmega as mavlink

from executive.autopilots.flavour import Flavour
from executive.autopilots.identity import Autopilot
from executive.autopilots.registry import flavour_for
from executive.autopilots.storage import ignored_fields
from executive.mavlink.mission_items import MissionItem, home_placeholder
from executive.mission.files.document import LANDING_COMMANDS, POI_COMMANDS, MissionDocument
from executive.mission.route.flown import flown_points
from executive.mission.types import MissionPlan, Poi


@dataclass(frozen=True)
class BuildParameters:
    altitude_m: float
    hold_s: float = 0.0
    acceptance_radius_m: float = 0.0  # 0: the autopilot's own (WPNAV_RADIUS, NAV_ACC_RAD)
    photo: bool = False
    end: str = "rtl"
    transit_layer: bool = False  # every leg at altitude_m but along a survey's runs (a fleet's layers)

    @classmethod
    def from_ports(cls, params: dict[str, Any]) -> BuildParameters:
        """From the parameters bound to a leaf's ports (BuildMission's, or any leaf's with its role)."""
        return cls(**{f.name: params[f.name] for f in dataclasses.fields(cls) if f.name in params})


AutopilotOrFlavour = Autopilot | Flavour | None


def photo_item(autopilot: AutopilotOrFlavour) -> MissionItem:
    """One photo, the way the autopilot takes it in a mission (its flavour's ``photo``)."""
    return flavour_for(autopilot).photo


def build_mission(pois: list[Poi], p: BuildParameters, autopilot: AutopilotOrFlavour,
                  start: tuple[float, float] | None, home: tuple[float, float] | None = None,
                  detours: Sequence[Sequence[tuple[float, float]]] = ()) -> MissionPlan:
    """Take-off at ``start``, one NAV_WAYPOINT per PoI (and a photo where asked), then RTL or LAND.

    ``detours`` (RoutePlan.detours): for each leg in flight order (take-off to the first PoI, PoI to PoI, and
    with RTL the last PoI to home), the corners it turns at to keep out of the fence zones; each becomes a
    NAV_WAYPOINT at the altitude of the PoI the leg leads to (the last one's for the way home).

    A PoI's own ``alt`` and ``hold_s`` (from a CSV, GeoJSON or mission file)
    take the place of the mission's ``altitude_m`` and ``hold_s``.

    With ``transit_layer`` (a fleet's vehicles, each on its own layer at ``altitude_m``), every leg is flown on
    the layer: a NAV_WAYPOINT at ``altitude_m`` over the PoI it leaves where that is off the layer (the climb
    back), its detours there, one over the PoI it leads to where that is off the layer (the descent), then the
    PoI; with RTL, the climb over the last PoI before it. A leg along a survey's run (the PoI's ``in_run``) stays
    at the survey's altitude: its lines are the work. Those waypoints are ``transit_seqs`` (and, being no PoI,
    ``detour_seqs`` too); the walk is executive.mission.route.flown's, the estimate's too. A change in flight's
    first leg, from where the vehicle is, climbs along the leg: a waypoint where it is would be reached at once,
    in the mission swap's window, and taken for the old mission's item of that seq.

    On ArduPilot seq 0 is a home placeholder: ArduPilot keeps seq 0 for home
    and overwrites whatever is sent there, so without it the take-off is lost.
    """
    if not pois:
        raise ValueError("no PoIs to fly")
    here = start or (0.0, 0.0)
    items: list[MissionItem] = []
    flavour = flavour_for(autopilot)
    home_slot = flavour.storage.home_slot
    if home_slot:
        items.append(home_placeholder(*(home or here), 0.0))
    items.append(MissionItem.at(mavlink.MAV_CMD_NAV_TAKEOFF, *here, p.altitude_m))
    yaw = flavour.waypoint_yaw
    poi_seqs: list[int] = []
    detour_seqs: list[int] = []
    transit_seqs: list[int] = []
    for point in flown_points(pois, p.altitude_m, p.transit_layer, detours, p.end == "rtl"):
        if point.poi is None:
            detour_seqs.append(len(items))
            if point.transit:
                transit_seqs.append(len(items))
            items.append(MissionItem.at(mavlink.MAV_CMD_NAV_WAYPOINT, point.lat, point.lon, point.alt_m, param4=yaw))
            continue
        poi = pois[point.poi]
        poi_seqs.append(len(items))
        hold = poi.hold_s if poi.hold_s is not None else p.hold_s
        items.append(MissionItem.at(mavlink.MAV_CMD_NAV_WAYPOINT, poi.lat, poi.lon, point.alt_m,
                                    param1=hold, param2=p.acceptance_radius_m, param4=yaw))
        if poi.photo if poi.photo is not None else p.photo:
            items.append(flavour.photo)
        if poi.trigger_m is not None:  # a survey's camera on (distance) or off (0); param3 1: one photo now
            items.append(MissionItem(mavlink.MAV_CMD_DO_SET_CAM_TRIGG_DIST, frame=mavlink.MAV_FRAME_MISSION,
                                     param1=poi.trigger_m, param3=1))
    end_seq = len(items)
    if p.end == "rtl":
        items.append(MissionItem(mavlink.MAV_CMD_NAV_RETURN_TO_LAUNCH, frame=mavlink.MAV_FRAME_MISSION))
    else:
        last = pois[-1]
        items.append(MissionItem.at(mavlink.MAV_CMD_NAV_LAND, last.lat, last.lon, 0.0))
    return MissionPlan(tuple(items), tuple(poi_seqs), end_seq, home_slot, detour_seqs=tuple(detour_seqs),
                       built_with=p, transit_seqs=tuple(transit_seqs))


def mission_from_file(document: MissionDocument, autopilot: AutopilotOrFlavour) -> MissionPlan:
    """A mission file's own items, as they are, for ``autopilot``.

    On ArduPilot seq 0 is home: the file's home row (or a placeholder, for a
    file without one, such as a plan or a WPL whose row 0 is the take-off) goes
    there, so that no item of the file is overwritten. PX4 has no home slot:
    the items start at seq 0. A PoI, for progress, is each waypoint or loiter
    with a position of its own.
    """
    if not document.items:
        raise ValueError(f"{document.path}: no mission items to upload")
    items = [it.mission_item() for it in document.items]
    home_slot = flavour_for(autopilot).storage.home_slot
    first = 0
    if home_slot:
        home = document.home
        items.insert(0, home_placeholder(home.lat, home.lon, home.alt) if home is not None else home_placeholder())
        first = 1
    poi_seqs = tuple(seq for seq, it in enumerate(document.items, start=first)
                     if it.command in POI_COMMANDS and it.located and not it.here)
    lands = document.items[-1].command in LANDING_COMMANDS
    return MissionPlan(tuple(items), poi_seqs, len(items) - 1, home_slot, lands)


def autopilot_notes(p: BuildParameters, autopilot: AutopilotOrFlavour) -> list[str]:
    """One line for each mission parameter that ``autopilot`` will not keep as given (its flavour's
    ``not_kept``: what governs it instead)."""
    flavour = flavour_for(autopilot)
    plan = build_mission([Poi(0.0, 0.0)], p, flavour, (0.0, 0.0))
    waypoint = plan.items[plan.poi_seqs[0]]
    notes = []
    for field in ignored_fields(waypoint, flavour.storage):
        text = flavour.not_kept.get((waypoint.command, field))
        if text is None:
            continue
        value = getattr(waypoint, field)
        notes.append(text.format(value=value, kept=math.trunc(value)))
    return notes
