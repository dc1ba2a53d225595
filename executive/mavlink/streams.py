"""The telemetry the executive asks its autopilot for, and how it asks: SET_MESSAGE_INTERVAL for each stream not
seen yet, HOME_POSITION by MAV_CMD_REQUEST_MESSAGE, and ArduPilot's legacy stream groups where that is not
enough; repeated until every stream flows, or an autopilot has shown it does not send one."""

from __future__ import annotations

import logging
from typing import Any

from executive.mavlink.mavutil_v2 import mavutil
from executive.mavlink.quirks import link_quirks

mavlink = mavutil.mavlink
log = logging.getLogger("bt_exec.link")

# Telemetry we ask for, with its rate in Hz (SET_MESSAGE_INTERVAL).
STREAMS_HZ = {
    mavlink.MAVLINK_MSG_ID_SYS_STATUS: 2.0,
    mavlink.MAVLINK_MSG_ID_GLOBAL_POSITION_INT: 10.0,
    mavlink.MAVLINK_MSG_ID_GPS_RAW_INT: 2.0,
    mavlink.MAVLINK_MSG_ID_MISSION_CURRENT: 2.0,
    mavlink.MAVLINK_MSG_ID_BATTERY_STATUS: 1.0,
    # ArduCopter 4.1 streams neither of these two unless asked for by id.
    mavlink.MAVLINK_MSG_ID_HOME_POSITION: 0.5,
    mavlink.MAVLINK_MSG_ID_EXTENDED_SYS_STATE: 2.0,
    # ArduPilot's EKF health, which WaitStandby waits for; ArduCopter SITL sends it on SERIAL0 only if asked.
    mavlink.MAVLINK_MSG_ID_EKF_STATUS_REPORT: 1.0,
}
# ArduPilot's legacy stream groups, the fallback for autopilots that ignore SET_MESSAGE_INTERVAL.
ARDUPILOT_DATA_STREAMS_HZ = {
    mavlink.MAV_DATA_STREAM_EXTENDED_STATUS: 2,  # SYS_STATUS, GPS_RAW_INT, MISSION_CURRENT
    mavlink.MAV_DATA_STREAM_POSITION: 10,  # GLOBAL_POSITION_INT
    mavlink.MAV_DATA_STREAM_EXTRA3: 1,  # BATTERY_STATUS, EKF_STATUS_REPORT
}
STREAM_REQUEST_PERIOD_S = 2.0
# An autopilot that has not sent a stream after this many requests does not have it.
STREAM_REQUEST_ATTEMPTS = 3
# A stream that came and stopped (an autopilot rebooted without the link dropping, another GCS changing its
# rates) is asked for again once silent this long, or for this many of its periods if longer.
STREAM_STOPPED_S = 5.0
STREAM_STOPPED_PERIODS = 5


class StreamRequests:
    """Which streams have been seen and asked for; the link calls :meth:`request` from its timers."""

    def __init__(self) -> None:
        self._next = 0.0
        self._seen: set[int] = set()
        self._last: dict[int, float] = {}
        self._attempts: dict[int, int] = {}
        self._asks: dict[int, int] = {}  # every ask, also those that do not count toward giving up

    def seen(self, msg_id: int, now: float) -> None:
        self._seen.add(msg_id)
        self._last[msg_id] = now

    def ask_at(self, now: float) -> None:
        """Ask again at ``now`` (the link came up)."""
        self._next = now

    def forget(self) -> None:
        """The link is down: every stream is to be asked for again when it is back."""
        self._seen.clear()
        self._attempts.clear()
        self._asks.clear()

    def request(self, link: Any, now: float) -> None:
        """Ask ``link``'s autopilot for every stream not seen yet, every STREAM_REQUEST_PERIOD_S."""
        if now < self._next:
            return
        self._next = now + STREAM_REQUEST_PERIOD_S
        for mid in [m for m in self._seen if m in STREAMS_HZ]:
            if now - self._last[mid] > max(STREAM_STOPPED_S, STREAM_STOPPED_PERIODS / STREAMS_HZ[mid]):
                self._seen.discard(mid)
                self._attempts.pop(mid, None)
                self._asks.pop(mid, None)
                log.info("%s stopped coming: asking for it again", mavlink.mavlink_map[mid].msgname)
        missing = []
        for mid in STREAMS_HZ:
            tries = self._attempts.get(mid, 0)
            if mid in self._seen:
                continue
            if tries < STREAM_REQUEST_ATTEMPTS:
                missing.append(mid)
            elif tries == STREAM_REQUEST_ATTEMPTS:
                self._attempts[mid] = tries + 1  # said once
                log.info("autopilot does not send %s when asked; going on without it",
                         mavlink.mavlink_map[mid].msgname if mid in mavlink.mavlink_map else mid)
        if not missing:
            return
        # A second ask for anything also asks for ArduPilot's stream groups (below). A HOME_POSITION asked for
        # while the autopilot has no position counts here: the groups' rates (SRn_*) are parameters ArduPilot keeps,
        # so after a reboot it streams again at once, and the reboot is seen by its time since boot.
        retry = any(self._asks.get(mid, 0) for mid in missing)
        homeless = link.store.snapshot().lat_deg is None
        for mid in missing:
            self._asks[mid] = self._asks.get(mid, 0) + 1
            # An autopilot sends HOME_POSITION only once it has a home, set at its first position fix (ArduPilot's
            # GCS_MAVLINK::send_home_position returns while !ahrs.home_is_set(); PX4's commander sets it at the
            # first global position), often long after we connected: until it has a position (its EKF origin:
            # GLOBAL_POSITION_INT not 0, 0), asking for it does not count toward "it does not send it".
            if not (mid == mavlink.MAVLINK_MSG_ID_HOME_POSITION and homeless):
                self._attempts[mid] = self._attempts.get(mid, 0) + 1
        ts, tc = link.target_system, link.target_component
        for mid in missing:
            link.send(link.mav.command_long_encode(
                ts, tc, mavlink.MAV_CMD_SET_MESSAGE_INTERVAL, 0,
                mid, 1e6 / STREAMS_HZ[mid], 0, 0, 0, 0, 0))
        if mavlink.MAVLINK_MSG_ID_HOME_POSITION in missing:
            link.send(link.mav.command_long_encode(
                ts, tc, mavlink.MAV_CMD_REQUEST_MESSAGE, 0,
                mavlink.MAVLINK_MSG_ID_HOME_POSITION, 0, 0, 0, 0, 0, 0))
        # Still missing after SET_MESSAGE_INTERVAL: ArduPilot's legacy stream groups.
        if link_quirks(link.mav_autopilot).data_stream_groups and retry:
            for stream, hz in ARDUPILOT_DATA_STREAMS_HZ.items():
                link.send(link.mav.request_data_stream_encode(ts, tc, stream, hz, 1))
