"""A plain pymavlink ground station for testing the simulator (independent of the executive)."""

from __future__ import annotations

import time

from pymavlink.dialects.v20 import ardupilotmega as mavlink2

from executive.mavlink.mavutil_v2 import mavutil

M = mavlink2


class Gcs:
    def __init__(self, port: int, sysid: int = 255, expect_heartbeat: bool = True):
        self.conn = mavutil.mavlink_connection(f"udpout:127.0.0.1:{port}", source_system=sysid,
                                               source_component=190, dialect="ardupilotmega")
        self.conn.mav.heartbeat_send(M.MAV_TYPE_GCS, M.MAV_AUTOPILOT_INVALID, 0, 0, 0)
        self.seen: list = []
        if expect_heartbeat:
            assert self.wait("HEARTBEAT", 5) is not None

    def recv(self, timeout=0.05):
        m = self.conn.recv_match(blocking=True, timeout=timeout)
        if m is not None and m.get_type() != "BAD_DATA":
            self.seen.append(m)
            return m
        return None

    def wait(self, kind, timeout=5.0, cond=lambda m: True):
        end = time.monotonic() + timeout
        while time.monotonic() < end:
            m = self.recv()
            if m is not None and m.get_type() == kind and cond(m):
                return m
        return None

    def wait_standby(self, timeout=10.0):
        return self.wait("HEARTBEAT", timeout, lambda m: m.system_status == M.MAV_STATE_STANDBY)

    def command(self, cmd, *params, timeout=3.0):
        p = list(params) + [0] * (7 - len(params))
        self.conn.mav.command_long_send(1, 1, cmd, 0, *p)
        ack = self.wait("COMMAND_ACK", timeout, lambda m: m.command == cmd)
        return None if ack is None else ack.result

    def set_mode(self, name):
        return self.command(M.MAV_CMD_DO_SET_MODE, M.MAV_MODE_FLAG_CUSTOM_MODE_ENABLED,
                            _ACM[name])

    def request_streams(self, hz=10):
        self.conn.mav.request_data_stream_send(1, 1, M.MAV_DATA_STREAM_ALL, hz, 1)
        for mid in (M.MAVLINK_MSG_ID_EXTENDED_SYS_STATE, M.MAVLINK_MSG_ID_HOME_POSITION):
            self.command(M.MAV_CMD_SET_MESSAGE_INTERVAL, mid, 1e6 / hz)

    def upload(self, items, timeout=30):
        """items: list of (command, frame, p1, lat, lon, alt)."""
        mav = self.conn.mav
        mav.mission_count_send(1, 1, len(items), 0)
        end = time.monotonic() + timeout
        while time.monotonic() < end:
            m = self.recv()
            if m is None:
                continue
            if m.get_type() in ("MISSION_REQUEST", "MISSION_REQUEST_INT"):
                cmd, frame, p1, lat, lon, alt = items[m.seq]
                mav.mission_item_int_send(1, 1, m.seq, frame, cmd, 0, 1, p1, 0, 0, 0,
                                          int(lat * 1e7), int(lon * 1e7), alt, 0)
            elif m.get_type() == "MISSION_ACK" and m.type != M.MAV_MISSION_INVALID_SEQUENCE:
                return m.type  # INVALID_SEQUENCE answers a duplicate; the upload goes on
        return None

    def download(self, timeout=30):
        mav = self.conn.mav
        mav.mission_request_list_send(1, 1, 0)
        count = self.wait("MISSION_COUNT", 5)
        items = []
        end = time.monotonic() + timeout
        while len(items) < count.count and time.monotonic() < end:
            mav.mission_request_int_send(1, 1, len(items), 0)
            m = self.wait("MISSION_ITEM_INT", 1, lambda m: m.seq == len(items))
            if m is not None:
                items.append(m)
        mav.mission_ack_send(1, 1, 0, 0)
        return items

    def close(self):
        self.conn.close()


_ACM = {"STABILIZE": 0, "AUTO": 3, "GUIDED": 4, "LOITER": 5, "RTL": 6, "LAND": 9}
