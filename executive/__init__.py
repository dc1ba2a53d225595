"""bt-exec: a behaviour-tree mission executive for MAVLink autopilots."""

__version__ = "0.1.0"
