"""BuildMission: turn the PoIs into MISSION_ITEM_INTs for the autopilot found."""

from __future__ import annotations

import logging

from behaviours.base import Leaf, Status
from executive.autopilots.registry import flavour_of
from executive.mission.builder import BuildParameters, autopilot_notes, build_mission, mission_from_file
from executive.mission.files import MissionDocument
from executive.mission.route.solver import RoutePlan
from executive.mission.types import END_ACTIONS, MissionPlan, Poi
from executive.schema.counts import counted
from executive.schema.ports import Output, Port, reads, writes
from executive.tree.blackboard import MissionContext
from executive.tree.registry import LeafRole

log = logging.getLogger("bt_exec.behaviours")


class BuildMission(Leaf):
    """Builds the mission: take-off, one waypoint per PoI, then RTL or LAND.

    Items are MISSION_ITEM_INT in MAV_FRAME_GLOBAL_RELATIVE_ALT_INT, built by
    :func:`executive.mission.builder.build_mission` for the autopilot found:
    on ArduPilot seq 0 is a home placeholder (ArduPilot keeps seq 0 for home)
    and a photo is MAV_CMD_DO_DIGICAM_CONTROL; on PX4 it is
    MAV_CMD_IMAGE_START_CAPTURE. A parameter the autopilot does not keep as
    given (ArduPilot's per-waypoint acceptance radius, a fractional hold) is
    logged once as a warning naming what governs it there.

    A mission file flown as it is (``file_mission``, from ``use: mission``)
    is taken item for item instead (:func:`executive.mission.builder.mission_from_file`):
    only ArduPilot's home slot is added.

    A route planned around fence zones (``route``, optional) adds its detour waypoints between the PoIs.

    Reads ``telemetry`` (home or current position), ``pois``, ``file_mission``
    (optional), ``in_flight_at_start`` (optional: in the air, the take-off is put at home), ``route``
    (optional), ``mission`` (optional: restarted in the air after a change in flight, the plan is the one that
    change left, from the killed run's flight log). Writes
    ``mission_plan``. Which autopilot it builds for is the snapshot's (HEARTBEAT.autopilot); it sends nothing.

    SUCCESS: the plan is on the blackboard. FAILURE: there are no PoIs (or no items).
    """

    roles = (LeafRole.BUILD_MISSION,)
    ports = (
        reads("pois", "pois", of=list[Poi], doc="the PoIs, in flight order"),
        reads("file_mission", "file_mission", of=MissionDocument | None,
              doc="a mission file's own items, flown as they are", optional=True),
        reads("mission", "mission", of=MissionContext, optional=True,
              doc="in the air after a change in flight (a restart), its plan is the one on board"),
        reads("in_flight", "in_flight_at_start", of=bool,
              doc="already flying: the take-off is at home, not here", optional=True),
        reads("route", "route", of=RoutePlan, doc="the planned route, whose detours around fence zones are flown",
              optional=True),
        writes("plan", "mission_plan", of=MissionPlan, role=Output.MISSION_PLAN, doc="the mission built"),
        Port("altitude_m", float, doc="take-off and cruise altitude above home", minimum=1.0, maximum=10000.0),
        Port("hold_s", float, BuildParameters.hold_s,
             "hover time at each PoI (NAV_WAYPOINT param1; whole seconds on ArduPilot)", minimum=0.0),
        Port("acceptance_radius_m", float, BuildParameters.acceptance_radius_m,
             "PoI reached within this distance (param2); 0: the autopilot's own (ArduPilot: always WPNAV_RADIUS)",
             minimum=0.0),
        Port("photo", bool, BuildParameters.photo, "take one photo at every PoI"),
        Port("end", str, BuildParameters.end, "rtl: come home and land; land: land at the last PoI",
             choices=END_ACTIONS),
        Port("transit_layer", bool, BuildParameters.transit_layer,
             "every leg at altitude_m, down to a PoI's own altitude only over it and along a survey's runs "
             "(a fleet's vehicles, each on its own layer)"),
    )

    def update(self) -> Status:
        t = self.telemetry
        autopilot = flavour_of(t.mav_autopilot, t.vehicle_type)
        params = BuildParameters.from_ports(vars(self.p))
        own = self.optional("file_mission")
        if own is not None:
            try:
                plan = mission_from_file(own, autopilot)
            except ValueError as exc:
                self.feedback_message = str(exc)
                return Status.FAILURE
            self.bb.plan = plan
            self.feedback_message = f"{len(plan.items)} items from {own.path}, as they are"
            return Status.SUCCESS
        ctx = self.optional("mission")
        changed = getattr(ctx, "changed_in_flight", None)
        if self.optional("in_flight") and changed is not None:
            # Restarted in the air after the mission changed in flight: the mission on board is that one.
            self.bb.plan = changed.plan
            self.feedback_message = f"{len(changed.plan.items)} items, as the flight's last change left them"
            return Status.SUCCESS
        try:
            start = (t.lat_deg, t.lon_deg) if t.lat_deg is not None and t.lon_deg is not None else None
            if self.optional("in_flight") and t.home is not None:  # built again in the air: it took off at home
                start = (t.home[0], t.home[1])
            route = self.optional("route")
            plan = build_mission(self.bb.pois, params, autopilot, start, t.home,
                                 route.detours if route is not None else ())
        except ValueError as exc:
            self.feedback_message = str(exc)
            return Status.FAILURE
        for note in autopilot_notes(params, autopilot):
            log.warning("%s", note)
        self.bb.plan = plan
        self.feedback_message = (f"{counted(len(plan.items), 'item')} for {counted(len(plan.poi_seqs), 'PoI')}, "
                                 f"end {self.p.end}")
        return Status.SUCCESS
