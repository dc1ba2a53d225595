"""BuildMission: turn the PoIs into MISSION_ITEM_INTs."""

from __future__ import annotations

import math

from executive.blackboard import MissionPlan
from executive.mission_items import MissionItem, home_placeholder
from executive.ports import Port
from executive.telemetry import FLAVOUR_PX4, mavlink

from behaviours.base import Leaf, Status


class BuildMission(Leaf):
    """Builds the mission: take-off, one waypoint per PoI, then RTL or LAND.

    Items are MISSION_ITEM_INT in MAV_FRAME_GLOBAL_RELATIVE_ALT_INT. On
    ArduPilot seq 0 is a home placeholder, because ArduPilot keeps seq 0 for
    home and overwrites whatever is sent there; without it the take-off item
    would be lost. A PoI with ``photo`` (or every PoI, with the ``photo``
    parameter) is followed by MAV_CMD_IMAGE_START_CAPTURE for one image.

    Reads ``pois``, ``telemetry`` (home or current position), ``vehicle``
    (autopilot flavour). Writes ``mission_plan``.

    SUCCESS: the plan is on the blackboard. FAILURE: there are no PoIs.
    """

    reads = ("telemetry", "vehicle", "pois")
    writes = ("mission_plan",)
    ports = (
        Port("altitude_m", float, doc="take-off and cruise altitude above home", minimum=1.0, maximum=10000.0),
        Port("hold_s", float, 0.0, "hover time at each PoI (NAV_WAYPOINT param1)", minimum=0.0),
        Port("acceptance_radius_m", float, 2.0, "PoI reached within this distance (param2)", minimum=0.0),
        Port("photo", bool, False, "take one photo at every PoI"),
        Port("end", str, "rtl", "rtl: come home and land; land: land at the last PoI", choices=("rtl", "land")),
    )

    def update(self) -> Status:
        pois = self.bb.pois
        if not pois:
            self.feedback_message = "no PoIs to fly"
            return Status.FAILURE
        t = self.telemetry
        vehicle = self.vehicle
        items: list[MissionItem] = []
        if vehicle.has_home_slot:
            here = t.home or ((t.lat_deg, t.lon_deg) if t.has_position else (0.0, 0.0))
            items.append(home_placeholder(*here, 0.0))
        start = (t.lat_deg, t.lon_deg) if t.has_position else (0.0, 0.0)
        items.append(MissionItem.at(mavlink.MAV_CMD_NAV_TAKEOFF, *start, self.p.altitude_m))
        yaw = math.nan if vehicle.flavour == FLAVOUR_PX4 else 0.0  # PX4: NaN keeps the yaw mode
        poi_seqs = []
        for poi in pois:
            poi_seqs.append(len(items))
            items.append(MissionItem.at(mavlink.MAV_CMD_NAV_WAYPOINT, poi.lat, poi.lon, self.p.altitude_m,
                                        param1=self.p.hold_s, param2=self.p.acceptance_radius_m,
                                        param4=yaw))
            if poi.photo if poi.photo is not None else self.p.photo:
                items.append(MissionItem(mavlink.MAV_CMD_IMAGE_START_CAPTURE, frame=mavlink.MAV_FRAME_MISSION,
                                         param3=1))
        end_seq = len(items)
        if self.p.end == "rtl":
            items.append(MissionItem(mavlink.MAV_CMD_NAV_RETURN_TO_LAUNCH, frame=mavlink.MAV_FRAME_MISSION))
        else:
            last = pois[-1]
            items.append(MissionItem.at(mavlink.MAV_CMD_NAV_LAND, last.lat, last.lon, 0.0))
        self.bb.mission_plan = MissionPlan(tuple(items), tuple(poi_seqs), end_seq, vehicle.has_home_slot)
        self.feedback_message = f"{len(items)} items for {len(pois)} PoIs, end {self.p.end}"
        return Status.SUCCESS
