"""What a PoI or mission file holds, in one shape for every format.

A PoI file (binary ``.poi``, CSV, GeoJSON) gives PoIs. A mission file (QGC WPL
110, QGroundControl ``.plan``, QGC's older ``.mission``) gives its own items,
its home position and, for ``.plan``, a geofence and rally points; its PoIs are
the positions of its navigation waypoints.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field, replace
from enum import StrEnum
from pathlib import Path

from pymavlink.dialects.v20 import ardupilotmega as mavlink

from executive.mavlink.mission_items import MissionItem
from executive.mavlink.names import command_name
from executive.mission.fence import FENCE_HOME_CIRCLE, FenceShape
from executive.mission.types import Poi

Params = tuple[float, float, float, float, float, float, float]

GLOBAL_FRAMES = frozenset({
    mavlink.MAV_FRAME_GLOBAL, mavlink.MAV_FRAME_GLOBAL_RELATIVE_ALT, mavlink.MAV_FRAME_GLOBAL_TERRAIN_ALT,
    mavlink.MAV_FRAME_GLOBAL_INT, mavlink.MAV_FRAME_GLOBAL_RELATIVE_ALT_INT, mavlink.MAV_FRAME_GLOBAL_TERRAIN_ALT_INT,
})
RELATIVE_FRAMES = frozenset({mavlink.MAV_FRAME_GLOBAL_RELATIVE_ALT, mavlink.MAV_FRAME_GLOBAL_RELATIVE_ALT_INT})
ABSOLUTE_FRAMES = frozenset({mavlink.MAV_FRAME_GLOBAL, mavlink.MAV_FRAME_GLOBAL_INT})
TERRAIN_FRAMES = frozenset({mavlink.MAV_FRAME_GLOBAL_TERRAIN_ALT, mavlink.MAV_FRAME_GLOBAL_TERRAIN_ALT_INT})

# Commands whose param5..7 are a place to fly to (lat/lon 0/0: "here", MAV_CMD docs).
LOCATED_NAV = frozenset({
    mavlink.MAV_CMD_NAV_WAYPOINT, mavlink.MAV_CMD_NAV_LOITER_UNLIM, mavlink.MAV_CMD_NAV_LOITER_TURNS,
    mavlink.MAV_CMD_NAV_LOITER_TIME, mavlink.MAV_CMD_NAV_LAND, mavlink.MAV_CMD_NAV_TAKEOFF,
    mavlink.MAV_CMD_NAV_LOITER_TO_ALT, mavlink.MAV_CMD_NAV_SPLINE_WAYPOINT, mavlink.MAV_CMD_NAV_VTOL_TAKEOFF,
    mavlink.MAV_CMD_NAV_VTOL_LAND, mavlink.MAV_CMD_NAV_PAYLOAD_PLACE, mavlink.MAV_CMD_NAV_ARC_WAYPOINT,
    mavlink.MAV_CMD_NAV_CONTINUE_AND_CHANGE_ALT,
})
# The navigation commands whose position a PoI is: the places to visit, not take-off or landing.
POI_COMMANDS = frozenset({
    mavlink.MAV_CMD_NAV_WAYPOINT, mavlink.MAV_CMD_NAV_SPLINE_WAYPOINT, mavlink.MAV_CMD_NAV_ARC_WAYPOINT,
    mavlink.MAV_CMD_NAV_LOITER_UNLIM, mavlink.MAV_CMD_NAV_LOITER_TURNS, mavlink.MAV_CMD_NAV_LOITER_TIME,
    mavlink.MAV_CMD_NAV_LOITER_TO_ALT,
})
# A mission ending on one of these puts the vehicle on the ground by itself.
LANDING_COMMANDS = frozenset({
    mavlink.MAV_CMD_NAV_RETURN_TO_LAUNCH, mavlink.MAV_CMD_NAV_LAND, mavlink.MAV_CMD_NAV_VTOL_LAND,
})
FENCE_COMMANDS = frozenset({
    FENCE_HOME_CIRCLE, mavlink.MAV_CMD_NAV_FENCE_RETURN_POINT, mavlink.MAV_CMD_NAV_FENCE_POLYGON_VERTEX_INCLUSION,
    mavlink.MAV_CMD_NAV_FENCE_POLYGON_VERTEX_EXCLUSION, mavlink.MAV_CMD_NAV_FENCE_CIRCLE_INCLUSION,
    mavlink.MAV_CMD_NAV_FENCE_CIRCLE_EXCLUSION,
})
RALLY_COMMANDS = frozenset({mavlink.MAV_CMD_NAV_RALLY_POINT})
# What takes one photo in a mission: ArduPilot's DO_DIGICAM_CONTROL (param5 shoot 1), the camera protocol's
# IMAGE_START_CAPTURE for a single image (param3 total 1).
PHOTO_COMMANDS = frozenset({mavlink.MAV_CMD_DO_DIGICAM_CONTROL, mavlink.MAV_CMD_IMAGE_START_CAPTURE})
# Flown by the executive's own take-off and end: never a note.
BUILT_COMMANDS = frozenset({mavlink.MAV_CMD_NAV_TAKEOFF, mavlink.MAV_CMD_NAV_VTOL_TAKEOFF}) | LANDING_COMMANDS


class FileFormat(StrEnum):
    """A PoI or mission file's format, as a mission's ``pois: {format: ...}`` and ``--format`` name it."""

    AUTO = "auto"  # decided by the file's content and name
    FLOAT64 = "float64"
    FLOAT32 = "float32"
    CSV = "csv"
    WPL = "wpl"
    PLAN = "plan"
    GEOJSON = "geojson"
    KML = "kml"  # and KMZ, its zip
    INLINE = "inline"  # the mission file's own list: never a file's
    SURVEY = "survey"  # a survey grid laid over a polygon (executive.mission.survey): never a file's



@dataclass(frozen=True)
class SourceItem:
    """One mission item as a file writes it: param1..7 (5..7 lat, lon, alt for a position)."""

    command: int
    frame: int
    params: Params
    autocontinue: int = 1
    where: str = field(default="", compare=False)  # "file:line" or "file:line: mission.items[3]"

    @property
    def lat(self) -> float:
        return self.params[4]

    @property
    def lon(self) -> float:
        return self.params[5]

    @property
    def alt(self) -> float:
        return self.params[6]

    @property
    def located(self) -> bool:
        """Its param5..7 are a position in a global frame."""
        return self.command in LOCATED_NAV and self.frame in GLOBAL_FRAMES

    @property
    def here(self) -> bool:
        """A located command at 0/0, which the autopilot takes as "where the vehicle is"."""
        return self.located and self.lat == 0.0 and self.lon == 0.0

    @property
    def name(self) -> str:
        return command_name(self.command)

    def mission_item(self, mission_type: int = mavlink.MAV_MISSION_TYPE_MISSION) -> MissionItem:
        return MissionItem.from_params(self.command, self.frame, self.params, autocontinue=self.autocontinue,
                                       mission_type=mission_type)

    @classmethod
    def from_mission_item(cls, item: MissionItem, where: str = "") -> SourceItem:
        return cls(item.command, item.frame, item.params, item.autocontinue, where)


@dataclass(frozen=True)
class MissionDocument:
    """A file read: its format, PoIs and, for a mission file, its own items, home, fence and rally points."""

    path: Path | None
    format: str  # a FileFormat, or a registered format's name
    pois: tuple[Poi, ...] = ()
    items: tuple[SourceItem, ...] | None = None  # a mission file's items, its home row left out
    home: SourceItem | None = None
    fence: tuple[FenceShape, ...] = ()
    rally: tuple[SourceItem, ...] = ()
    notes: tuple[str, ...] = ()  # what a person should know: rows not used, fence counts
    poi_notes: tuple[str, ...] = ()  # how a mission file's items became PoIs (for use: pois)
    ordered: bool = False  # the PoIs' order is the flight's (a survey grid): no route is planned over them

    @property
    def is_mission(self) -> bool:
        return self.items is not None

    @property
    def home_position(self) -> tuple[float, float] | None:
        if self.home is None or (self.home.lat == 0.0 and self.home.lon == 0.0):
            return None
        return (self.home.lat, self.home.lon)


def pois_from_items(items: tuple[SourceItem, ...], home: SourceItem | None) -> tuple[list[Poi], list[str]]:
    """The PoIs a mission file stands for: the positions of its waypoints and loiters, in order.

    A waypoint's hold (NAV_WAYPOINT param1) and a timed loiter's (NAV_LOITER_TIME param1) become the PoI's
    ``hold_s``; a photo item after a PoI (DO_DIGICAM_CONTROL, IMAGE_START_CAPTURE) makes it ``photo: true``.
    Take-off and landing are left out (the executive builds its own take-off and end); every other item is
    noted as not kept. An altitude is kept relative to home: as written in a relative frame, less the home
    row's altitude in an absolute frame; above terrain it is not kept (the mission's ``altitude_m`` is flown).
    """
    pois: list[Poi] = []
    notes = []
    for item in items:
        if item.command in PHOTO_COMMANDS and not item.located:
            if pois:
                pois[-1] = replace(pois[-1], photo=True)
            else:
                notes.append(f"{item.where}: {item.name} before the first waypoint: no PoI to take its photo at; "
                             f"not kept")
            continue
        if item.command not in POI_COMMANDS or not item.located:
            if item.command not in BUILT_COMMANDS:
                notes.append(f"{item.where}: {item.name} not kept (use: pois keeps the waypoints' positions, holds "
                             f"and photos; use: mission flies the file's own items)")
            continue
        if item.here:
            notes.append(f"{item.where}: {item.name} at 0/0 (\"here\") has no position of its own; not a PoI")
            continue
        alt: float | None = None
        if item.frame in RELATIVE_FRAMES:
            alt = item.alt
        elif item.frame in ABSOLUTE_FRAMES and home is not None and home.alt:
            alt = item.alt - home.alt
        elif item.frame in TERRAIN_FRAMES:
            notes.append(f"{item.where}: altitude {item.alt:g} m above terrain not kept; altitude_m is flown")
        hold = None
        if item.command in (mavlink.MAV_CMD_NAV_WAYPOINT, mavlink.MAV_CMD_NAV_LOITER_TIME):
            hold = item.params[0] if math.isfinite(item.params[0]) and item.params[0] > 0 else None
        elif item.command in (mavlink.MAV_CMD_NAV_LOITER_UNLIM, mavlink.MAV_CMD_NAV_LOITER_TURNS,
                              mavlink.MAV_CMD_NAV_LOITER_TO_ALT):
            notes.append(f"{item.where}: {item.name} flown as a PoI with no hold (only a time is kept as one)")
        if alt is not None and not math.isfinite(alt):
            alt = None
        pois.append(Poi(item.lat, item.lon, alt=alt, hold_s=hold, where=item.where))
    return pois, notes
