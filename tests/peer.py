"""A scripted autopilot on UDP loopback, made of plain pymavlink, for link and protocol tests."""

import threading
import time

from pymavlink.dialects.v20 import ardupilotmega as M

from executive.mavlink.mavutil_v2 import mavutil


class PeerAutopilot:
    """sysid 1 compid 1: records what it receives; subclasses add heartbeats and answers."""

    heartbeat_period_s = 0.3

    def __init__(self):
        self.conn = mavutil.mavlink_connection("udpin:127.0.0.1:0", source_system=1, source_component=1,
                                               dialect="ardupilotmega")
        self.port = self.conn.port.getsockname()[1]
        self.me = M.MAVLink(self.conn, srcSystem=1, srcComponent=1)
        self.received = []  # (monotonic time, message)
        self.stop = threading.Event()
        self.thread = threading.Thread(target=self._run, daemon=True)
        self.thread.start()

    @property
    def url(self) -> str:
        return f"udpout:127.0.0.1:{self.port}"

    def _run(self):
        next_hb = 0.0
        while not self.stop.is_set():
            m = self.conn.recv_match(blocking=True, timeout=0.02)
            if m is not None and m.get_type() != "BAD_DATA":
                self.received.append((time.monotonic(), m))
                self.on_message(m)
            now = time.monotonic()
            if now >= next_hb and self.conn.clients:  # someone to talk to
                next_hb = now + self.heartbeat_period_s
                self.on_heartbeat_time()

    def on_message(self, m):
        pass

    def on_heartbeat_time(self):
        self.me.heartbeat_send(M.MAV_TYPE_QUADROTOR, M.MAV_AUTOPILOT_ARDUPILOTMEGA, 0, 0, M.MAV_STATE_STANDBY)

    def of_type(self, kind):
        return [m for _, m in self.received if m.get_type() == kind]

    def close(self):
        self.stop.set()
        self.thread.join(2)
        self.conn.close()
