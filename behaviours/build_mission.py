"""BuildMission: turn the PoIs into MISSION_ITEM_INTs for the autopilot found."""

from __future__ import annotations

import logging

from executive.mission_builder import BuildParameters, autopilot_notes, build_mission
from executive.ports import Port

from behaviours.base import Leaf, Status

log = logging.getLogger("bt_exec.behaviours")


class BuildMission(Leaf):
    """Builds the mission: take-off, one waypoint per PoI, then RTL or LAND.

    Items are MISSION_ITEM_INT in MAV_FRAME_GLOBAL_RELATIVE_ALT_INT, built by
    :func:`executive.mission_builder.build_mission` for the autopilot's flavour:
    on ArduPilot seq 0 is a home placeholder (ArduPilot keeps seq 0 for home)
    and a photo is MAV_CMD_DO_DIGICAM_CONTROL; on PX4 it is
    MAV_CMD_IMAGE_START_CAPTURE. A parameter the autopilot does not keep as
    given (ArduPilot's per-waypoint acceptance radius, a fractional hold) is
    logged once as a warning naming what governs it there.

    Reads ``pois``, ``telemetry`` (home or current position), ``vehicle``
    (autopilot flavour). Writes ``mission_plan``.

    SUCCESS: the plan is on the blackboard. FAILURE: there are no PoIs.
    """

    reads = ("telemetry", "vehicle", "pois")
    writes = ("mission_plan",)
    ports = (
        Port("altitude_m", float, doc="take-off and cruise altitude above home", minimum=1.0, maximum=10000.0),
        Port("hold_s", float, 0.0, "hover time at each PoI (NAV_WAYPOINT param1; whole seconds on ArduPilot)",
             minimum=0.0),
        Port("acceptance_radius_m", float, 0.0,
             "PoI reached within this distance (param2); 0: the autopilot's own (ArduPilot: always WPNAV_RADIUS)",
             minimum=0.0),
        Port("photo", bool, False, "take one photo at every PoI"),
        Port("end", str, "rtl", "rtl: come home and land; land: land at the last PoI", choices=("rtl", "land")),
    )

    def update(self) -> Status:
        t = self.telemetry
        flavour = self.vehicle.flavour
        params = BuildParameters(**vars(self.p))
        try:
            plan = build_mission(self.bb.pois, params, flavour,
                                 (t.lat_deg, t.lon_deg) if t.has_position else None, t.home)
        except ValueError as exc:
            self.feedback_message = str(exc)
            return Status.FAILURE
        for note in autopilot_notes(params, flavour):
            log.warning("%s", note)
        self.bb.mission_plan = plan
        self.feedback_message = f"{len(plan.items)} items for {len(plan.poi_seqs)} PoIs, end {self.p.end}"
        return Status.SUCCESS
