"""The live view: one page (HTML, CSS and a script of its own, no framework, no CDN, no build step) that draws
the tree, the vehicle, the map and the timeline from the onboard API, in the browser.

Served by executive.api.server at ``/``; ``bt-exec view LOG`` serves it over a replayed flight
(executive.api.recording), and ``bt-exec view LOG -o FILE.html`` writes it as one self-contained file.
The tree is drawn by graphviz on the executive's side, once, with the conventions of ``bt-exec render``
(executive.review.render); the page colours that drawing by each tick's statuses.
"""

from __future__ import annotations

import json
from functools import cache
from importlib import resources
from typing import Any

ASSETS = {"view.js": "text/javascript", "view.css": "text/css", "index.html": "text/html"}


@cache
def asset(name: str) -> str:
    return resources.files(__package__).joinpath(name).read_text(encoding="utf-8")


def tree_drawing(diagram: Any) -> dict[str, Any]:
    """The tree as the page draws it: ``svg`` (graphviz's, or None without the ``dot`` program: the page then
    draws an outline), ``ids`` (node name -> SVG id) and a ``note`` saying why there is no drawing.
    ``diagram`` is a render.Diagram, its ``{"source", "ids"}`` as a flight log's header keeps it, or None."""
    from executive.review.render import Diagram, RenderError
    if diagram is None:
        return {"svg": None, "ids": {}, "note": "no drawing of this tree (the log's header has none)"}
    if isinstance(diagram, dict):
        diagram = Diagram(str(diagram.get("source", "")), dict(diagram.get("ids") or {}))
    try:
        return {"svg": diagram.svg(), "ids": diagram.ids, "note": None}
    except RenderError as exc:
        return {"svg": None, "ids": diagram.ids, "note": str(exc)}


def standalone(view: dict[str, Any], recording: dict[str, Any]) -> str:
    """The page with its script, style and a replayed flight in it: one file that opens with no server."""
    data = json.dumps({"view": view, "recording": recording}, default=str, allow_nan=False)
    data = data.replace("</", "<\\/")  # the JSON cannot end the <script> element it is in
    text = asset("index.html")
    text = text.replace('<link rel="stylesheet" href="view/view.css">', f"<style>\n{asset('view.css')}</style>")
    text = text.replace('<script src="view/view.js"></script>',
                        f"<script>window.BT_EXEC_DATA = {data};</script>\n<script>\n{asset('view.js')}</script>")
    return text
