"""The onboard API (``bt-exec run --api``): the flight's state for the companion computer's other programs, and
their requests (add PoIs, skip, pause, resume, abort, set an input), which the tree's leaves carry out."""

# Where the API listens by default: `run --api` without a value, `view`, and the clients (`poi`, `pause`, ...).
DEFAULT_PORT = 8470
DEFAULT_BIND = f"127.0.0.1:{DEFAULT_PORT}"
