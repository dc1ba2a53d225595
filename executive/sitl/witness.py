"""The autopilot's own record of a fleet mission, whatever its executive did: a listener on a port nobody else
holds (ArduCopter SITL's SERIAL2), writing what the autopilot says there to a tlog of its own.

A vehicle whose executive was killed with -9 has a tlog that ends at the kill, while its autopilot flies the
mission it was given on to its end (ArduCopter in AUTO needs nobody on the link: ``FS_GCS_ENABLE`` is 0 by
default). The witness hears it: each MISSION_ITEM_REACHED (sent on every channel), its position and whether it is
armed, to the landing.
"""

from __future__ import annotations

import time
from pathlib import Path
from typing import Any

from executive.mavlink.mavutil_v2 import mavutil
from executive.sitl.faults import AutopilotTime
from executive.sitl.second_port import SecondPort

M = mavutil.mavlink
# What the witness asks for on its port (Hz of the autopilot's time): where it is, and its mission's progress.
STREAMS = ((M.MAVLINK_MSG_ID_GLOBAL_POSITION_INT, 2.0), (M.MAVLINK_MSG_ID_MISSION_CURRENT, 1.0),
           (M.MAVLINK_MSG_ID_SYSTEM_TIME, 5.0))


class Witness(SecondPort):
    """A listener on ``url`` (``tcp:HOST:PORT``), its every message into ``tlog``; ``clock`` hears the
    autopilot's time (SYSTEM_TIME)."""

    source_system = 253
    recv_timeout_s = 0.2

    def __init__(self, url: str, tlog: Path, clock: AutopilotTime | None = None) -> None:
        super().__init__(url, "sitl-witness")
        self.tlog = tlog
        self.clock = clock
        self.armed: bool | None = None
        self.mode: str | None = None
        self.reached: list[tuple[float, int]] = []  # (time.monotonic(), seq)
        self.heard_at: float | None = None
        self._unheard = {"GLOBAL_POSITION_INT", "MISSION_CURRENT", "SYSTEM_TIME"}
        self.start()

    def opened(self, conn: Any) -> None:
        conn.setup_logfile(str(self.tlog), mode="wb")

    def each_second(self, conn: Any) -> None:
        for msg_id, hz in STREAMS:  # asked again each second until heard
            if self.target is not None and mavutil.mavlink.mavlink_map[msg_id].msgname in self._unheard:
                conn.mav.command_long_send(*self.target, M.MAV_CMD_SET_MESSAGE_INTERVAL, 0, msg_id, 1e6 / hz,
                                           0, 0, 0, 0, 0)

    def heard(self, conn: Any, msg: Any) -> None:
        kind = msg.get_type()
        self._unheard.discard(kind)
        if kind == "HEARTBEAT" and msg.autopilot != M.MAV_AUTOPILOT_INVALID:
            self.armed = bool(msg.base_mode & M.MAV_MODE_FLAG_SAFETY_ARMED)
            self.mode = mavutil.mode_string_v10(msg)
            self.heard_at = time.monotonic()
        elif kind == "SYSTEM_TIME" and self.clock is not None:
            self.clock.heard(msg.time_boot_ms)
        elif kind == "MISSION_ITEM_REACHED" and (not self.reached or self.reached[-1][1] != msg.seq):
            self.reached.append((time.monotonic(), int(msg.seq)))

    def wait_disarmed(self, until: float) -> bool:
        """Until it says it is disarmed, or ``until`` (time.monotonic()); whether it did."""
        while time.monotonic() < until:
            if self.armed is False:
                return True
            time.sleep(0.2)
        return self.armed is False

    def record(self, since: float | None, speedup: float) -> dict[str, Any]:
        """What it heard, times in the vehicles' seconds from ``since`` (the release, time.monotonic())."""
        def t(at: float) -> float | None:
            return None if since is None else round((at - since) * speedup, 1)
        return {"armed": self.armed, "mode": self.mode, "tlog": str(self.tlog),
                "reached": [{"fleet_s": t(at), "seq": seq} for at, seq in self.reached]}
