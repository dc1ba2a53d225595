"""GeofenceBreach: too far from home, too high, or outside the mission's zones."""

from __future__ import annotations

from typing import Any

from behaviours.base import Status
from behaviours.emergency import EmergencyCondition
from executive.mission.geodesy import distance_m
from executive.schema.ports import Port, reads
from executive.tree.blackboard import Emergency, MissionContext
from executive.tree.registry import LeafRole


class GeofenceBreach(EmergencyCondition):
    """Fires when the vehicle is farther than ``max_distance_m`` from home,
    higher than ``max_altitude_m`` above it (either 0: off), or outside an
    inclusion zone or inside an exclusion zone of the mission's fence (the
    same shapes the autopilot was given, ``mission.geofence``); latches.

    Home is HOME_POSITION; where the autopilot never sent one, the position
    where the vehicle was first seen armed.

    Reads ``telemetry``, ``emergency``, ``mission`` (optional: its zones). Writes ``emergency``,
    ``emergency_detail``.

    SUCCESS: breached (now or earlier). FAILURE: inside, not armed, or post-flight.
    """

    branch = Emergency.GEOFENCE
    roles = (LeafRole.GEOFENCE,)
    ports = (
        Port("max_distance_m", float, 0.0, "horizontal distance from home (0: off)", minimum=0.0),
        Port("max_altitude_m", float, 0.0, "altitude above home (0: off)", minimum=0.0),
        reads("mission", "mission", of=MissionContext, doc="the mission, whose fence zones hold too",
              optional=True),
    )

    def __init__(self, name: str | None = None, **params: Any) -> None:
        super().__init__(name, **params)
        self._armed_at: tuple[float, float] | None = None

    def update(self) -> Status:
        if self.fired:
            return Status.SUCCESS
        t = self.telemetry
        if self.post_flight(t) or not t.armed or t.lat_deg is None or t.lon_deg is None:
            return Status.FAILURE
        if self._armed_at is None:
            self._armed_at = (t.lat_deg, t.lon_deg)
        home = t.home or self._armed_at
        distance = distance_m(home[0], home[1], t.lat_deg, t.lon_deg)
        if self.p.max_distance_m and distance > self.p.max_distance_m:
            self.latch(f"{distance:.0f} m from home > {self.p.max_distance_m:g} m")
            self.feedback_message = f"beyond {self.p.max_distance_m:g} m from home"
            return Status.SUCCESS
        if self.p.max_altitude_m and t.alt_rel_m is not None and t.alt_rel_m > self.p.max_altitude_m:
            self.latch(f"altitude {t.alt_rel_m:.0f} m > {self.p.max_altitude_m:g} m")
            self.feedback_message = f"above {self.p.max_altitude_m:g} m"
            return Status.SUCCESS
        context = self.optional("mission")
        zones = context.geofence.shapes if context is not None else ()
        for shape in zones:
            inside = shape.contains(t.lat_deg, t.lon_deg, home)
            if inside is not None and inside != shape.inclusion:
                where = "outside" if shape.inclusion else "inside"
                self.latch(f"{where} the {shape.label}" + (f" ({shape.where})" if shape.where else ""))
                self.feedback_message = f"{where} a fence zone"
                return Status.SUCCESS
        self.feedback_message = "inside the geofence"
        return Status.FAILURE
