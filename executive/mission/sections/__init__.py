"""The sections of a mission file that are the mission's own, each checked with file:line: ``fence:``, ``rally:``
and ``autopilot_fence:`` (:mod:`.fence`), ``pois: {survey: ...}`` (:mod:`.survey`).

The mission file itself, which binds these to a tree file, is :mod:`executive.flight.mission_file`: it sits above
the tree layer, since a mission holds its tree and builds it.
"""
