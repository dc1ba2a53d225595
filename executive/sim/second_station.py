"""A second ground station on the autopilot's other link (a QGroundControl on a telemetry radio): it uploads a
mission of its own through the autopilot's mission protocol and sets its item 1 (MISSION_SET_CURRENT).

The exchange runs on that station's link, not the executive's: the real autopilots answer a transfer only on
the link it came from. ArduCopter 4.1 SITL says nothing of it on another link (its "Flight plan received" and
MISSION_ACK went to the uploader only, measured); what the executive sees is what follows: MISSION_CURRENT at
the station's item 1, the new mission's MISSION_CURRENT.total (PX4, newer ArduPilot) and its items reached.
"""

from __future__ import annotations

import math
from typing import Any

from pymavlink.dialects.v20 import ardupilotmega as mavlink2

from executive.sim.mission_server import MissionServer

STATION = (255, 190)  # QGroundControl's system and component ids
LEG_M = 60.0  # the station's waypoints: a small square south-west of home, at 30 m


class SecondStation:
    """Uploads ``waypoints`` NAV_WAYPOINTs and an RTL to ``sim`` (a SimAutopilot) as another station would."""

    def __init__(self, sim: Any) -> None:
        self.sim = sim
        self.link = mavlink2.MAVLink(None, srcSystem=STATION[0], srcComponent=STATION[1])
        self.parser = mavlink2.MAVLink(None)
        self._outbox: list[Any] = []  # what the autopilot answers on the station's link
        self.acked: int | None = None

    def _answer(self, msg: Any) -> bool:
        self._outbox.append(msg)
        return True

    def _from_station(self, msg: Any) -> Any:
        """The message as the autopilot receives it from the station (packed and parsed: its source ids)."""
        return self.parser.decode(bytearray(msg.pack(self.link)))

    def _item(self, seq: int, items: list[tuple[int, float, float, float]], home_slot: bool) -> Any:
        command, lat, lon, alt = items[seq]
        frame = mavlink2.MAV_FRAME_GLOBAL if home_slot and seq == 0 else mavlink2.MAV_FRAME_GLOBAL_RELATIVE_ALT_INT
        target = self.sim.mav.srcSystem, self.sim.mav.srcComponent
        return self.link.mission_item_int_encode(*target, seq, frame, command, 0, 1, 0, 0, 0, 0,
                                                 round(lat * 1e7), round(lon * 1e7), alt)

    def replace_mission(self, waypoints: int, now: float) -> int | None:
        """The whole upload, then item 1 set current; the MISSION_ACK's result (None if none came)."""
        sim, model = self.sim, self.sim.model
        main = sim.server
        server = MissionServer(self._answer, model, main.capacity)  # the station's link's own transfer
        server.legacy_requests, server.home_slot = main.legacy_requests, main.home_slot
        server.store, server.store_fence_or_rally, server.fence_problem = \
            main.store, main.store_fence_or_rally, main.fence_problem
        home = model.home or (model.lat, model.lon, 0.0)
        per_deg_lon = 111_195.0 * math.cos(math.radians(home[0]))
        items = [(mavlink2.MAV_CMD_NAV_WAYPOINT, home[0] - LEG_M * (1 + n % 2) / 111_195.0,
                  home[1] - LEG_M * (1 + n // 2) / per_deg_lon, 30.0) for n in range(waypoints)]
        items.append((mavlink2.MAV_CMD_NAV_RETURN_TO_LAUNCH, 0.0, 0.0, 0.0))
        if main.home_slot:
            items.insert(0, (mavlink2.MAV_CMD_NAV_WAYPOINT, home[0], home[1], 0.0))
        target = sim.mav.srcSystem, sim.mav.srcComponent
        server.handle(self._from_station(self.link.mission_count_encode(*target, len(items), 0)), sim.mav, now)
        for _ in range(4 * len(items)):  # each item asked for once; a few spare turns
            answers, self._outbox[:] = list(self._outbox), []
            for msg in answers:
                kind = msg.get_type()
                if kind == "MISSION_ACK":
                    self.acked = msg.type
                elif kind in ("MISSION_REQUEST", "MISSION_REQUEST_INT"):
                    server.handle(self._from_station(self._item(msg.seq, items, main.home_slot)), sim.mav, now)
            if self.acked is not None:
                break
        if self.acked == mavlink2.MAV_MISSION_ACCEPTED:  # then "set current item" 1: MISSION_SET_CURRENT, no ack
            server.handle(self._from_station(self.link.mission_set_current_encode(*target, 1)), sim.mav, now)
        return self.acked
