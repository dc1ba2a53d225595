"""How to reach the autopilot: one type from the mission file's ``connection`` to the link, and its ports.

Kept apart from the link itself, so that reading and checking a mission (``bt-exec check``) never loads
pymavlink's mavutil.
"""

from __future__ import annotations

from dataclasses import dataclass

from pymavlink.dialects.v20 import ardupilotmega as mavlink

from executive.schema.ports import Port


@dataclass
class LinkConfig:
    url: str = ""  # any pymavlink connection string; "" until the mission or --connect gives one
    baud: int = 115200
    source_system: int = 1
    source_component: int = mavlink.MAV_COMP_ID_ONBOARD_COMPUTER
    target_system: int | None = None  # fly only this sysid (None: the first autopilot heard)
    link_timeout_s: float = 3.0
    connect_timeout_s: float = 30.0  # no autopilot heard at the start this long: exit 3
    # False: ask for no telemetry streams until request_streams() (the CLI first checks whom it found)
    streams: bool = True
    tlog: str | None = None  # a .tlog of every packet, both directions (executive.mavlink.tlog)
    poll_transfers: bool = True  # poll the port while a mission transfer runs (latency over CPU)
    signing_key: bytes | None = None  # MAVLink 2 signing (executive.mavlink.signing): sign all, accept only verified

    @property
    def is_serial(self) -> bool:
        """A serial port (a baud rate applies), not a network socket: pymavlink's own reading of the string."""
        return self.url.split(":", 1)[0].lower() not in NETWORK_SCHEMES


NETWORK_SCHEMES = frozenset({"udp", "udpin", "udpout", "udpbcast", "tcp", "tcpin", "mcast"})


# The mission file's ``connection`` keys: the fields of LinkConfig a user sets, with their ranges.
CONNECTION_PORTS = (
    Port("url", str, None, "pymavlink connection string: /dev/ttyAMA0, udpin:0.0.0.0:14550, tcp:127.0.0.1:5760"),
    Port("baud", int, LinkConfig.baud, "serial baud rate", minimum=1, maximum=12_000_000),
    Port("source_system", int, LinkConfig.source_system, "our MAVLink system id", minimum=1, maximum=255),
    Port("source_component", int, LinkConfig.source_component,
         "our component id (MAV_COMP_ID_ONBOARD_COMPUTER)", minimum=1, maximum=255),
    Port("target_system", int, None, "fly only this sysid (default: the first autopilot heard)", minimum=1,
         maximum=255),
    Port("link_timeout_s", float, LinkConfig.link_timeout_s, "no autopilot HEARTBEAT for this long: link lost",
         minimum=0.5),
    Port("connect_timeout_s", float, LinkConfig.connect_timeout_s, "give up (exit 3) if no autopilot is heard",
         minimum=0.1),
)
