"""A simulated ArduCopter-like autopilot speaking MAVLink 2 over UDP or a PTY.

It plays the autopilot's side of every protocol the executive speaks, and on
purpose shares none of the executive's protocol code (only pymavlink and
plain constants): a bug written once on both sides would cancel out.
"""
