"""The wire: the link to one autopilot (pymavlink on one reader thread), telemetry, signing, the telemetry
log, and the command and mission protocols as small state machines."""
