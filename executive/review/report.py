"""The post-flight report: one self-contained HTML file from a flight's JSON-lines log (and its .tlog).

No network: the plots are matplotlib SVG written into the page, the tree is
graphviz SVG (or a note, without the ``dot`` program), and there is no script,
font or tile from elsewhere. matplotlib is the ``report`` extra
(``pip install -e '.[report]'``), so the aircraft's install stays small.
"""

from __future__ import annotations

import html
import io
import logging
import math
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from executive.review.render import RenderError, log_diagram
from executive.review.replay import Event, records, timeline
from executive.schema.ports import Output

log = logging.getLogger(__name__)


class ReportError(Exception):
    """No report can be made; the message says why (and how to fix it)."""


@dataclass
class Flight:
    """What the log tells, as series to plot."""

    header: dict[str, Any] | None = None
    summary: dict[str, Any] | None = None
    events: list[Event] = field(default_factory=list)
    statuses: dict[str, str] = field(default_factory=dict)
    track: list[tuple[float, float, float]] = field(default_factory=list)  # (t, lat, lon)
    altitude: list[tuple[float, float]] = field(default_factory=list)
    battery: list[tuple[float, float]] = field(default_factory=list)
    plan: dict[str, Any] | None = None


def read_flight(log: Path, tlog: Path | None = None) -> Flight:
    flight = Flight()
    flight.header, flight.events, flight.summary = timeline(log)
    lat = lon = None
    start_time = None
    for _, record in records(log):
        t = float(record.get("t", 0.0))
        if start_time is None and "time" in record:
            start_time = float(record["time"]) - t
        flight.statuses.update(record.get("nodes") or {})
        tel = record.get("telemetry") or {}
        lat, lon = tel.get("lat_deg", lat), tel.get("lon_deg", lon)
        if ("lat_deg" in tel or "lon_deg" in tel) and lat is not None and lon is not None:
            flight.track.append((t, lat, lon))
        if tel.get("alt_rel_m") is not None:
            flight.altitude.append((t, tel["alt_rel_m"]))
        if tel.get("battery_remaining_pct") is not None:
            flight.battery.append((t, tel["battery_remaining_pct"]))
        plan = (record.get("blackboard") or {}).get(Output.MISSION_PLAN)
        if plan:
            flight.plan = plan
    if tlog is not None:
        flight.track, flight.altitude = tlog_track(tlog, start_time or 0.0) or (flight.track, flight.altitude)
    return flight


def tlog_track(tlog: Path, start: float) -> tuple[list[tuple[float, float, float]], list[tuple[float, float]]] | None:
    """The track and altitude at GLOBAL_POSITION_INT's rate, from the telemetry log (None: it has none);
    ReportError for a file that is no tlog."""
    from executive.mavlink.mavutil_v2 import mavutil
    try:
        conn = mavutil.mavlink_connection(str(tlog), dialect="ardupilotmega")
    except OSError as exc:
        raise ReportError(f"{tlog}: cannot read: {exc.strerror or exc}") from None
    not_tlog = f"{tlog}: not a tlog (a MAVLink telemetry log, as bt-exec run --tlog or a ground station writes)"
    if not isinstance(conn, (mavutil.mavmmaplog, mavutil.mavlogfile)):  # a DataFlash .bin, a text .log
        raise ReportError(f"{not_tlog}: pymavlink reads it as {type(conn).__name__}")
    track, alt, packets = [], [], 0
    while (msg := conn.recv_match()) is not None:
        if msg.get_type() == "BAD_DATA":
            continue
        packets += 1
        if msg.get_type() != "GLOBAL_POSITION_INT":
            continue
        if msg.get_srcComponent() != 1 or (msg.lat == 0 and msg.lon == 0):
            continue
        t = msg._timestamp - start
        track.append((t, msg.lat / 1e7, msg.lon / 1e7))
        alt.append((t, msg.relative_alt / 1000.0))
    if not packets:
        raise ReportError(f"{not_tlog}: no MAVLink packets in it")
    if not track:
        log.warning("%s: no GLOBAL_POSITION_INT from the autopilot: the track is the flight log's", tlog)
    return (track, alt) if track else None


def _svg(fig: Any) -> str:
    buf = io.StringIO()
    fig.savefig(buf, format="svg", bbox_inches="tight")
    import matplotlib.pyplot as plt
    plt.close(fig)
    text = buf.getvalue()
    return text[text.index("<svg"):]


def _home(flight: Flight) -> tuple[float, float] | None:
    """Where the flight started: the first position flown, else the plan's home item."""
    if flight.track:
        return flight.track[0][1], flight.track[0][2]
    items = (flight.plan or {}).get("items") or []
    if items and (items[0].get("x") or items[0].get("y")):
        return items[0]["x"] / 1e7, items[0]["y"] / 1e7
    return None


def _scale_length(span_m: float) -> float:
    """A round length (1, 2 or 5 times a power of ten) about a fifth of ``span_m``."""
    target = max(span_m / 5, 1e-3)
    power = 10 ** math.floor(math.log10(target))
    return float(max(m * power for m in (1, 2, 5) if m * power <= target))


def _draw_fence(ax: Any, fence: dict[str, Any], xy: Any, home: tuple[float, float]) -> list[str]:
    """The fence's zones (inclusion green, exclusion red and hatched) and rally points; returns notes for a
    shape the view cannot hold (a home circle of ``max_distance_m`` far beyond the route)."""
    from matplotlib.patches import Circle, Patch, Polygon
    shapes = list(fence.get("shapes") or [])
    if fence.get("max_distance_m"):
        shapes.append({"kind": "circle", "inclusion": True, "around_home": True, "radius_m": fence["max_distance_m"],
                       "label": f"max_distance_m {fence['max_distance_m']:g} m"})
    x0, x1 = ax.get_xlim()
    y0, y1 = ax.get_ylim()
    notes, labelled = [], set()
    for shape in shapes:
        colour = "tab:green" if shape.get("inclusion") else "tab:red"
        kind = "inclusion zone" if shape.get("inclusion") else "exclusion zone"
        style: dict[str, Any] = {"fill": not shape.get("inclusion"), "facecolor": (1, 0, 0, 0.12),
                                 "edgecolor": colour, "lw": 1.5, "ls": "-" if shape.get("inclusion") else "--",
                                 "hatch": None if shape.get("inclusion") else "//",
                                 "label": None if kind in labelled else kind}
        if shape.get("kind") == "circle":
            cx, cy = (0.0, 0.0) if shape.get("around_home") or not shape.get("center") else xy(*shape["center"])
            r = float(shape["radius_m"])
            if math.hypot(max(abs(x0 - cx), abs(x1 - cx)), max(abs(y0 - cy), abs(y1 - cy))) < r:
                notes.append(f"{shape.get('label') or kind}: beyond this view")
                continue
            patch: Patch = Circle((cx, cy), r, **style)
        else:
            patch = Polygon([xy(lat, lon) for lat, lon in shape["vertices"]], closed=True, **style)
        ax.add_patch(patch)
        labelled.add(kind)
    for n, (lat, lon, *_) in enumerate(fence.get("rally") or [], start=1):
        x, y = xy(lat, lon)
        ax.plot(x, y, "^", color="tab:green", ms=9, mec="black", label="rally point" if n == 1 else None)
        ax.annotate(f"R{n}", (x, y), textcoords="offset points", xytext=(6, -10), fontsize=9, color="darkgreen")
    return notes


def _route_plot(flight: Flight) -> str:
    """The planned route, the flown track, the fence and rally points, in metres east and north of home
    (equal metres both ways, so a square field is square), with a scale bar."""
    import matplotlib.pyplot as plt
    from matplotlib.ticker import MaxNLocator
    from mpl_toolkits.axes_grid1.anchored_artists import AnchoredSizeBar  # type: ignore[import-untyped]

    from executive.mission.fence import local_xy
    fig, ax = plt.subplots(figsize=(7, 6))
    home = _home(flight)
    if home is None:
        ax.text(0.5, 0.5, "(the log has no position)", ha="center", transform=ax.transAxes)
        return _svg(fig)

    def xy(lat: float, lon: float) -> tuple[float, float]:
        return local_xy(lat, lon, *home)
    fence = ((flight.header or {}).get("fence") or {})
    if flight.plan:
        items = flight.plan.get("items", [])
        located = [xy(it["x"] / 1e7, it["y"] / 1e7) for it in items if it.get("x") or it.get("y")]
        if located:
            ax.plot([p[0] for p in located], [p[1] for p in located], "--", color="tab:blue", lw=1.5,
                    label="planned route")
        for n, seq in enumerate(flight.plan.get("poi_seqs", []), start=1):
            x, y = xy(items[seq]["x"] / 1e7, items[seq]["y"] / 1e7)
            ax.plot(x, y, "o", color="tab:blue", ms=7)
            ax.annotate(str(n), (x, y), textcoords="offset points", xytext=(5, 5), fontsize=9, color="tab:blue")
    if flight.track:
        track = [xy(p[1], p[2]) for p in flight.track]
        ax.plot([p[0] for p in track], [p[1] for p in track], "-", color="tab:red", lw=1.2, label="flown track")
    ax.plot(0, 0, "ks", ms=8, label="home")
    # The view holds the route, the track, the zones' vertices, small circles and the rally points.
    for shape in fence.get("shapes") or []:
        if shape.get("kind") == "polygon":
            for lat, lon in shape["vertices"]:
                ax.plot(*xy(lat, lon), alpha=0)
    for lat, lon, *_ in fence.get("rally") or []:
        ax.plot(*xy(lat, lon), alpha=0)
    ax.set_aspect("equal", adjustable="datalim")
    ax.margins(0.08)
    ax.autoscale_view()
    notes = _draw_fence(ax, fence, xy, home)
    ax.xaxis.set_major_locator(MaxNLocator(6))
    ax.yaxis.set_major_locator(MaxNLocator(6))
    ax.set_xlabel(f"metres east of home ({home[0]:.6f}, {home[1]:.6f})")
    ax.set_ylabel("metres north of home")
    x0, x1 = ax.get_xlim()
    length = _scale_length(x1 - x0)
    ax.add_artist(AnchoredSizeBar(ax.transData, length, f"{length:g} m", "lower right", pad=0.5, sep=4,
                                  frameon=True, size_vertical=0))
    for n, note in enumerate(notes):
        ax.text(0.99, 0.99 - 0.05 * n, note, transform=ax.transAxes, ha="right", va="top", fontsize=9,
                color="darkred")
    ax.grid(alpha=0.3)
    ax.legend(loc="upper left", fontsize=9, framealpha=0.85)
    ax.set_title("Planned route, flown track, fence and rally points")
    return _svg(fig)


def _series_plot(flight: Flight) -> str:
    import matplotlib.pyplot as plt
    params = (flight.header or {}).get("parameters", {})
    fig, (alt_ax, bat_ax) = plt.subplots(2, 1, figsize=(8, 5.5), sharex=True)
    if flight.altitude:
        alt_ax.plot([p[0] for p in flight.altitude], [p[1] for p in flight.altitude], color="tab:green",
                    label="altitude above home")
    ceiling = params.get("max_altitude_m")
    if ceiling:
        alt_ax.axhline(ceiling, color="red", ls=":", label=f"geofence ceiling {ceiling:g} m")
    alt_ax.set_ylabel("m")
    alt_ax.legend(fontsize=8, loc="best")
    alt_ax.grid(alpha=0.3)
    if flight.battery:
        bat_ax.plot([p[0] for p in flight.battery], [p[1] for p in flight.battery], color="tab:purple",
                    label="battery remaining")
    for key, colour in (("battery_low_pct", "orange"), ("battery_critical_pct", "red")):
        if params.get(key):
            bat_ax.axhline(params[key], color=colour, ls=":", label=f"{key} {params[key]:g} %")
    bat_ax.set_ylabel("%")
    bat_ax.set_xlabel("seconds since the start")
    bat_ax.legend(fontsize=8, loc="best")
    bat_ax.grid(alpha=0.3)
    fig.suptitle("Altitude and battery")
    return _svg(fig)


def _tree_svg(flight: Flight) -> str:
    nodes = (flight.header or {}).get("nodes") or []
    if not nodes:
        return "<p>(the log has no tree header)</p>"
    try:
        return log_diagram(nodes, flight.statuses).svg()
    except RenderError:
        return "<p>(the tree needs graphviz's dot program: sudo apt-get install graphviz)</p>"


def report_html(flight: Flight, title: str) -> str:
    try:
        import matplotlib
    except ImportError:
        raise ReportError("the report draws its plots with matplotlib: .venv/bin/pip install -e '.[report]'") \
            from None
    matplotlib.use("Agg")
    import logging
    logging.getLogger("matplotlib").setLevel(logging.WARNING)
    s = flight.summary or {}
    rows = "".join(f"<tr><th>{html.escape(str(k))}</th><td>{html.escape(str(v))}</td></tr>" for k, v in (
        ("result", s.get("result")), ("reason", s.get("reason")), ("exit code", s.get("exit_code")),
        ("PoIs reached", f"{s.get('pois_reached')}/{s.get('pois_total')}"),
        ("emergencies", ", ".join(s.get("emergencies") or []) or "none"),
        ("duration", f"{s.get('duration_s')} s"), ("upload", f"{s.get('upload_s')} s")))
    timeline_rows = "".join(
        f'<tr class="{html.escape(e.kind)}"><td>{e.t:.3f}</td><td>{html.escape(e.kind)}</td>'
        f"<td>{html.escape(e.text)}</td></tr>" for e in flight.events)
    result = html.escape(str(s.get("result", "unknown")))
    return f"""<!DOCTYPE html>
<html lang="en"><head><meta charset="utf-8"><title>{html.escape(title)}</title>
<style>
body {{ font-family: Helvetica, Arial, sans-serif; margin: 24px; color: #222; }}
h1 {{ font-size: 22px; }} h2 {{ font-size: 17px; margin-top: 28px; }}
table {{ border-collapse: collapse; }} td, th {{ border: 1px solid #ccc; padding: 3px 8px; text-align: left;
font-size: 13px; }}
.result-completed {{ color: #080; }} .result-aborted, .result-no_link, .result-mission_replaced {{ color: #b00; }}
tr.emergency td {{ background: #fdd; }} tr.result td {{ font-weight: bold; }}
.plot svg {{ max-width: 100%; height: auto; }}
</style></head><body>
<h1>{html.escape(title)}: <span id="result" class="result-{result}">{result}</span></h1>
<table id="summary">{rows}</table>
<h2>Route</h2><div class="plot" id="route">{_route_plot(flight)}</div>
<h2>Altitude and battery</h2><div class="plot" id="series">{_series_plot(flight)}</div>
<h2>Tree at the end</h2><div class="plot" id="tree">{_tree_svg(flight)}</div>
<h2>Timeline</h2><table id="timeline"><tr><th>t (s)</th><th>kind</th><th>what</th></tr>{timeline_rows}</table>
</body></html>
"""


def write_report(log: Path, out: Path, tlog: Path | None = None) -> Flight:
    flight = read_flight(log, tlog)
    title = (flight.header or {}).get("mission") or log.stem
    out.write_text(report_html(flight, str(title)))
    return flight
