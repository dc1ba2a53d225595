"""Route planning over the PoIs (solver, local_search), the flight it needs (estimate), and the worker
process that plans in flight (worker)."""

# The most a route is planned over: PX4 1.17 SITL stores 10000 items, ArduCopter 4.1 SITL 650. Here, not in the
# solver, so that a PoI file is held to it (executive.mission.files.checks) without loading the solver.
MAX_POIS = 10_000
