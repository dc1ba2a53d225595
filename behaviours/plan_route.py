"""PlanRoute: order the PoIs into a short route, and check the battery can fly it."""

from __future__ import annotations

import dataclasses
import logging

from behaviours.base import Leaf, Status
from executive.ports import Port, reads, updates, writes
from executive.route import METHODS, FlightModel, Stop, estimate_flight_s, plan_route
from executive.telemetry import distance_m

log = logging.getLogger("bt_exec.behaviours")


class PlanRoute(Leaf):
    """Orders the PoIs to minimise the distance flown from the take-off point
    (:func:`executive.route.plan_route`: geodesics on WGS84; ``best`` is exact
    up to 12 PoIs), closed back home for ``end: rtl`` and open for ``end:
    land``. A mission file flown as it is (``use: mission``) keeps its order.

    Then checks the flight before anything is uploaded: every PoI within
    ``max_distance_m`` of home, and the estimated flight time (climb, legs at
    ``cruise_speed_mps``, holds, return, descent) as a share of the pack's
    ``endurance_min`` no more than the charge left above ``battery_reserve_pct``.

    Reads ``telemetry`` (home or position: the take-off point; battery),
    ``pois``, ``file_mission`` (optional). Writes ``pois`` (in flight order),
    ``route`` (order, length, estimated time and battery).

    SUCCESS: the route is planned and the battery covers it (or its charge is
    not reported: a warning says so). FAILURE: no take-off point yet, a PoI
    beyond ``max_distance_m``, or not enough battery (the feedback gives the
    numbers).
    """

    ports = (
        updates("pois", "pois", "the PoIs, put in flight order"),
        reads("file_mission", "file_mission", "a mission file flown as it is keeps its order", optional=True),
        writes("route", "route", "the planned order, length and estimated flight"),
        Port("method", str, "best", "best (shortest), nearest (greedy) or as-given", choices=METHODS),
        Port("end", str, "rtl", "rtl: the route closes at home; land: it ends at the last PoI",
             choices=("rtl", "land")),
        Port("altitude_m", float, doc="cruise altitude above home, where a PoI gives none", minimum=1.0,
             maximum=10000.0),
        Port("hold_s", float, 0.0, "hover time at each PoI, where a PoI gives none", minimum=0.0),
        Port("cruise_speed_mps", float, FlightModel.cruise_mps, "horizontal speed, for the estimate "
             "(ArduCopter WPNAV_SPEED, PX4 MPC_XY_CRUISE)", minimum=0.1),
        Port("climb_speed_mps", float, FlightModel.climb_mps, "climb rate, for the estimate", minimum=0.1),
        Port("descent_speed_mps", float, FlightModel.descent_mps, "descent rate, for the estimate", minimum=0.1),
        Port("endurance_min", float, FlightModel.endurance_s / 60, "flight time on a full pack", minimum=0.1),
        Port("battery_reserve_pct", float, 20.0, "charge that must be left on landing", minimum=0.0,
             maximum=100.0),
        Port("max_distance_m", float, 0.0, "every PoI within this of home (0: no limit)", minimum=0.0),
    )

    def update(self) -> Status:
        t = self.telemetry
        start = t.home or ((t.lat_deg, t.lon_deg) if t.lat_deg is not None and t.lon_deg is not None else None)
        if start is None:
            self.feedback_message = "no home or position yet: no take-off point to plan from"
            return Status.FAILURE
        pois = list(self.bb.pois)
        if not pois:
            self.feedback_message = "no PoIs to plan a route over"
            return Status.FAILURE
        if self.p.max_distance_m:
            for number, poi in enumerate(pois, start=1):
                d = distance_m(*start, poi.lat, poi.lon)
                if d > self.p.max_distance_m:
                    self.feedback_message = (f"{poi.label(number)} ({poi.where}) is {d:.0f} m from home, beyond "
                                             f"max_distance_m {self.p.max_distance_m:g} m")
                    return Status.FAILURE
        own_order = self.optional("file_mission") is not None
        method = "as-given" if own_order else self.p.method
        closed = self.p.end == "rtl"
        route = plan_route(start, [(p.lat, p.lon) for p in pois], method, closed)
        ordered = [pois[i] for i in route.order]
        model = FlightModel(self.p.cruise_speed_mps, self.p.climb_speed_mps, self.p.descent_speed_mps,
                            self.p.endurance_min * 60.0)
        stops = [Stop(p.lat, p.lon, p.alt if p.alt is not None else self.p.altitude_m,
                      p.hold_s if p.hold_s is not None else self.p.hold_s) for p in ordered]
        seconds = estimate_flight_s(start, stops, closed, model)
        route = dataclasses.replace(route, flight_time_s=seconds, battery_needed_pct=model.battery_pct(seconds))
        self.bb.pois = ordered
        self.bb.route = route
        needed = route.battery_needed_pct or 0.0
        about = (f"{len(pois)} PoIs, {route.length_m:.0f} m ({method}), about {seconds / 60:.1f} min "
                 f"and {needed:.0f} % of the pack")
        charge = t.battery_remaining_pct
        if charge is None:
            log.warning("battery charge not reported: the route's %.0f %% could not be checked", needed)
            self.feedback_message = f"{about}; battery charge unknown"
            return Status.SUCCESS
        if needed > charge - self.p.battery_reserve_pct:
            self.feedback_message = (f"not enough battery: the route needs about {needed:.0f} % ({about}); "
                                     f"{charge:.0f} % left less the {self.p.battery_reserve_pct:g} % reserve is "
                                     f"{charge - self.p.battery_reserve_pct:.0f} %")
            return Status.FAILURE
        self.feedback_message = f"{about}; battery {charge:.0f} %"
        return Status.SUCCESS
