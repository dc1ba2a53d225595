"""Route planning over the PoIs (solver, local_search), the flight it needs (estimate), and the worker
process that plans in flight (worker)."""
