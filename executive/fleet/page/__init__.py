"""The fleet's live page: one HTML page, its style and a script of its own (no framework, no CDN, no build step)
that draws every vehicle of the fleet on one map, each in its colour, and the fleet's timeline, from the
coordinator's document (``GET /api/v1/fleet``, served by executive.fleet.view)."""

from __future__ import annotations

from functools import cache
from importlib import resources

ASSETS = {"fleet.js": "text/javascript", "fleet.css": "text/css", "index.html": "text/html"}


@cache
def asset(name: str) -> str:
    return resources.files(__package__).joinpath(name).read_text(encoding="utf-8")
