"""One flight, assembled in one place: a loaded mission and its options become the link, the telemetry store, the
vehicle, the tree, the runner and the onboard API (:class:`executive.flight.flight.Flight`).

``bt-exec run`` parses its options into :class:`executive.flight.options.FlightOptions` and flies a ``Flight``; a
campaign flies its flights through the same object, in its own process.
"""
