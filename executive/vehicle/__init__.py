"""The vehicle interface: everything a behaviour may do to the autopilot, and its implementation over a link."""
