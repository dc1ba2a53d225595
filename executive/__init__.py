"""bt-exec: a behaviour-tree mission executive for MAVLink autopilots."""

import os

# pymavlink picks its wire protocol when mavutil is first imported: MAVLink 2.
os.environ.setdefault("MAVLINK20", "1")

__version__ = "0.1.0"
