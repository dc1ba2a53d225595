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

CONNECTION_FORMS = ("a serial device (/dev/ttyACM0, /dev/serial/by-id/...), tcp:HOST:PORT, tcpin:HOST:PORT, "
                    "udpin:HOST:PORT, udpout:HOST:PORT, udp:HOST:PORT, udpbcast:HOST:PORT, mcast:[HOST:]PORT, "
                    "unix:PATH")

# Schemes whose rest is HOST:PORT, as pymavlink's mavutil.mavlink_connection splits them; a listening one may
# leave HOST empty (all interfaces).
_HOST_PORT = {"tcp": False, "udpout": False, "udpbcast": False, "wsserver": False, "tcpin": True, "udpin": True,
              "udp": True}


def url_problem(url: str) -> str | None:
    """Why ``url`` cannot be a connection at all (bad input, exit 2), with the forms expected, or None. Only the
    form is checked: a serial device that is not there yet (an autopilot still booting) or a host that does not
    resolve yet is no link (exit 3), as it may come."""
    why = _form_problem(url)
    if why is None:
        return None
    return f"{url!r} cannot be a connection: {why}" + ("" if CONNECTION_FORMS in why else
                                                         f"; the forms: {CONNECTION_FORMS}")


def _form_problem(url: str) -> str | None:
    scheme, sep, rest = url.partition(":")
    scheme = scheme.lower()
    if not sep:
        return None if url.strip() == url and url else "expected " + CONNECTION_FORMS
    if scheme in _HOST_PORT:
        return _host_port_problem(rest, _HOST_PORT[scheme])
    if scheme in ("unix", "uds"):
        return None if rest else "unix: needs the socket's path (unix:PATH)"
    if scheme == "mcast":
        parts = rest.split(":") if rest else []
        return None if len(parts) <= 2 and all(_port(p) is not None for p in parts[-1:]) \
            else "expected mcast:, mcast:PORT or mcast:HOST:PORT"
    if scheme in ("ws", "wss"):
        host = rest.removeprefix("//").split(":")
        return None if len(host) == 2 and host[0] and _port(host[1]) is not None else \
            f"expected {scheme}:HOST:PORT"
    if url.lower().endswith((".tlog", ".log", ".bin", ".raw", ".mavlink", ".px4log")) or \
            url.lower().startswith("csv:"):
        return None  # pymavlink's log files
    if url.startswith("/"):
        return ("pymavlink reads a name with ':' as a UDP address, so this serial device cannot be opened by "
                "that name: give its /dev/serial/by-id/ name or /dev/ttyACM0-like name")
    if len(url.split(":")) == 2 and _host_port_problem(url, False) is None:
        return None  # HOST:PORT, pymavlink's UDP without a scheme
    return "expected " + CONNECTION_FORMS


def _host_port_problem(rest: str, listening: bool) -> str | None:
    parts = rest.split(":")
    if len(parts) != 2:
        return f"expected HOST:PORT after the scheme, not {rest!r}"
    host, port = parts
    if not host and not listening:
        return "the host is missing (HOST:PORT)"
    if _port(port) is None:
        return f"the port must be a whole number from 0 to 65535, not {port!r}"
    return None


def _port(text: str) -> int | None:
    return int(text) if text.isdigit() and int(text) <= 65535 else None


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
