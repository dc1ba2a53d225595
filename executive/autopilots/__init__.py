"""What each autopilot does differently: one flavour object per autopilot and vehicle class (flavour.py), the
built-in ones registered (registry.py) whenever any of this package is imported, so that the link layer below
knows their quirks."""

from executive.autopilots import registry as registry
