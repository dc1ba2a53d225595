"""Fault campaigns: a mission flown many times on the simulator against random but reproducible faults, each
flight checked against rules that must never break (``bt-exec campaign``).

``stepped`` flies one flight on the stepped clock (the executive and the simulator in one thread, on one
simulated time), ``schedule`` draws each flight's world and faults from the campaign's seed, ``flight`` flies
one and keeps its logs, ``invariants`` holds each flight's own tlog and flight log to the rules, ``engines``
runs the flights on a local pool or on Ray, and ``report`` gathers them into JSON and HTML.
"""
