"""The onboard API (``bt-exec run --api``): the flight's state for the companion computer's other programs, and
their requests (add PoIs, skip, pause, resume, abort, set an input), which the tree's leaves carry out."""
