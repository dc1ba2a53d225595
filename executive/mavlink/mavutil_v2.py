"""pymavlink's mavutil, imported speaking MAVLink 2 and the ardupilotmega dialect.

mavutil picks its wire protocol and its default dialect once, when it is first imported, from the environment:
MAVLink 1 and the ``all`` dialect unless told. Every module of the executive that needs mavutil imports it from
here, so whoever imports first, the link speaks MAVLink 2 (signing, extensions) with the dialect it asks for.
"""

import os

os.environ.setdefault("MAVLINK20", "1")
os.environ.setdefault("MAVLINK_DIALECT", "ardupilotmega")

from pymavlink import mavutil

__all__ = ["mavutil"]
