"""A finished flight, from its JSON-lines log (and .tlog), as the live view replays it: the document of every
logged tick, as the changes from the tick before (``frames``), made by the same section functions as the live
document (executive.api.state), so that the page draws a replay exactly as it draws a flight.

The page folds the frames up to the slider's tick; the track is the .tlog's GLOBAL_POSITION_INT where one is
given, else the positions the log holds.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

from executive.api.state import VIEW_PARAMETERS, diff, sections
from executive.review.replay import records, timeline


def recording(log: Path, tlog: Path | None = None) -> dict[str, Any]:
    """``{"view", "diagram", "frames", "events", "track", "summary"}`` of one flight log. Raises
    executive.review.replay.ReplayError (a file that is no flight log) or report.ReportError (a bad tlog)."""
    header, events, summary = timeline(log)
    nodes: list[dict[str, Any]] = list((header or {}).get("nodes") or [])
    index = {n["name"]: i for i, n in enumerate(nodes)}
    status = ["INVALID"] * len(nodes)
    feedback = [""] * len(nodes)
    telemetry: dict[str, Any] = {}
    outputs: dict[str, Any] = {}
    frames: list[dict[str, Any]] = []
    track: list[list[float]] = []
    lat = lon = None
    previous: dict[str, Any] | None = None
    known: dict[int, dict[str, Any]] = {}
    start_time: float | None = None
    for _, record in records(log):
        if "header" in record:
            continue
        t = float(record.get("t", 0.0))
        if start_time is None and "time" in record:
            start_time = float(record["time"]) - t
        for name, value in (record.get("nodes") or {}).items():
            if name in index:
                status[index[name]] = value
        for name, text in (record.get("feedback") or {}).items():
            if name in index:
                feedback[index[name]] = text or ""
        tel = record.get("telemetry") or {}
        telemetry.update(tel)
        outputs.update(record.get("blackboard") or {})
        lat, lon = tel.get("lat_deg", lat), tel.get("lon_deg", lon)
        if ("lat_deg" in tel or "lon_deg" in tel) and lat is not None and lon is not None and (lat or lon):
            track.append([round(t, 3), lat, lon])
        now = {"mission": (header or {}).get("mission"), "telemetry": dict(telemetry), **sections(outputs, known),
               "tree": [dict(node, status=s, feedback=f) for node, s, f in zip(nodes, status, feedback)],
               "inputs": {}, "link": None}
        changes = diff(now, previous)
        if changes or previous is None or "events" in record or "summary" in record:
            frames.append({"t": round(t, 3), "tick": int(record["tick"]), "changes": changes})
        previous = now
    if tlog is not None:
        from executive.review.report import tlog_track
        from_tlog = tlog_track(tlog, start_time or 0.0)
        if from_tlog is not None:
            track = [[round(t, 3), la, lo] for t, la, lo in from_tlog[0]]
    params = (header or {}).get("parameters") or {}
    view = {"mission": (header or {}).get("mission") or log.stem, "nodes": nodes,
            "fence": (header or {}).get("fence"), "started": start_time,
            "parameters": {k: v for k, v in params.items() if k in VIEW_PARAMETERS}, "log": str(log),
            "summary": summary}
    diagram = (header or {}).get("diagram")
    if diagram is None and nodes:
        from executive.review.render import log_diagram
        made = log_diagram(nodes)
        diagram = {"source": made.source, "ids": made.ids}
    return {"view": view, "diagram": diagram, "frames": frames, "summary": summary, "track": track,
            "events": [{"n": n, "t": e.t, "time": (start_time or 0.0) + e.t, "kind": e.kind, "message": e.text}
                       for n, e in enumerate(events, start=1)]}
