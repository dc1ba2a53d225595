"""The post-flight report's route plot (metres, equal both ways, a scale, the fence and rally points) and its
tree at the end (an emergency condition that did not fire is not drawn as a failure)."""

from __future__ import annotations

import json
from typing import Any

import pytest

from executive.mission.fence import EARTH_RADIUS_M

pytest.importorskip("matplotlib")

HOME = (-30.0720, -51.1200)


def _offset(east_m: float, north_m: float) -> tuple[float, float]:
    import math
    return (HOME[0] + math.degrees(north_m / EARTH_RADIUS_M),
            HOME[1] + math.degrees(east_m / (EARTH_RADIUS_M * math.cos(math.radians(HOME[0])))))


def _item(lat: float, lon: float) -> dict[str, Any]:
    return {"command": 16, "frame": 6, "x": round(lat * 1e7), "y": round(lon * 1e7), "z": 40.0}


def _flight(tmp_path, fence: dict[str, Any] | None = None):
    """A log of a flight over a 1,500 m square east of home, flown corner to corner and home."""
    from executive.review.report import read_flight
    corners = [_offset(e, n) for e, n in ((100, 0), (1600, 0), (1600, -1500), (100, -1500))]
    plan = {"items": [_item(*HOME)] + [_item(*c) for c in corners] + [_item(*HOME)], "poi_seqs": [1, 2, 3, 4]}
    track = [HOME] + corners + [HOME]
    records = [{"t": 0.0, "tick": 0, "header": {"mission": "square", "parameters": {}, "nodes": [],
                                                "fence": fence or {}}}]
    records += [{"t": float(i), "tick": i + 1, "telemetry": {"lat_deg": lat, "lon_deg": lon, "alt_rel_m": 40},
                 **({"blackboard": {"mission_plan": plan}} if i == 0 else {})} for i, (lat, lon) in enumerate(track)]
    log = tmp_path / "flight.jsonl"
    log.write_text("".join(json.dumps(r) + "\n" for r in records))
    return read_flight(log)


def _drawn(monkeypatch, flight):
    """The route plot's figure (and the SVG text it would give)."""
    import matplotlib
    matplotlib.use("Agg")
    from executive.review import report
    figures = []
    real = report._svg
    monkeypatch.setattr(report, "_svg", lambda fig: (figures.append(fig), real(fig))[1])
    svg = report._route_plot(flight)
    return figures[0], svg


def test_the_route_is_in_equal_metres_with_a_scale_and_labels_that_do_not_overlap(tmp_path, monkeypatch):
    fig, svg = _drawn(monkeypatch, _flight(tmp_path))
    ax = fig.axes[0]
    # The route (home and a 1,500 m square east of it: 1,600 m by 1,500 m) is drawn in those proportions.
    lo, hi = ax.transData.transform([ax.lines[0].get_xydata().min(axis=0), ax.lines[0].get_xydata().max(axis=0)])
    width, height = abs(hi[0] - lo[0]), abs(hi[1] - lo[1])
    assert height == pytest.approx(width * 1500 / 1600, rel=0.02), (width, height)
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    canvas = FigureCanvasAgg(fig)
    canvas.draw()
    renderer = canvas.get_renderer()
    for axis in (ax.xaxis, ax.yaxis):
        boxes = [t.get_window_extent(renderer) for t in axis.get_ticklabels() if t.get_visible() and t.get_text()]
        assert len(boxes) >= 3
        assert not any(a.overlaps(b) for i, a in enumerate(boxes) for b in boxes[i + 1:]), \
            [t.get_text() for t in axis.get_ticklabels()]
    assert "metres east of home" in ax.get_xlabel() and "metres north of home" in ax.get_ylabel()
    assert "500 m" in svg or "200 m" in svg  # the scale bar's label: a round fifth of the view


def test_the_route_shows_the_fence_zones_and_rally_points(tmp_path, monkeypatch):
    zone = [list(_offset(e, n)) for e, n in ((500, -500), (700, -500), (700, -700), (500, -700))]
    fence = {"shapes": [
        {"kind": "polygon", "inclusion": False, "label": "exclusion polygon of 4 vertices", "vertices": zone,
         "center": None, "radius_m": 0, "around_home": False},
        {"kind": "circle", "inclusion": False, "label": "exclusion circle of 80 m",
         "vertices": [], "center": list(_offset(1200, -1000)), "radius_m": 80, "around_home": False},
        {"kind": "circle", "inclusion": True, "label": "inclusion circle of 1200 m",
         "vertices": [], "center": None, "radius_m": 1200, "around_home": True}],
        "max_distance_m": 20000, "max_altitude_m": 120,
        "rally": [[*_offset(-200, -300), 30], [*_offset(1700, 100), 30]]}
    fig, _svg = _drawn(monkeypatch, _flight(tmp_path, fence))
    ax = fig.axes[0]
    labels = ax.get_legend_handles_labels()[1]
    assert {"exclusion zone", "inclusion zone", "rally point", "planned route", "flown track"} <= set(labels)
    assert len(ax.patches) == 3  # two exclusions and the home circle; max_distance_m is far beyond the view
    assert "max_distance_m 20000 m: beyond this view" in [t.get_text() for t in ax.texts]
    assert {"R1", "R2"} <= {t.get_text() for t in ax.texts}
    # Every zone and rally point is inside the view.
    x0, x1 = ax.get_xlim()
    _y0, y1 = ax.get_ylim()
    assert x0 < -200 and x1 > 1700 and y1 > 100


def _node_statements(dot: str) -> dict[str, str]:
    """Each node's statement in a dot source, by the first line of its label."""
    import re
    return {m.group(1).split("\n")[0]: m.group(0) for m in re.finditer(r'\[label="([^"]*)"[^\]]*\]', dot)}


def test_the_tree_at_the_end_draws_emergencies_that_did_not_fire_quiet_not_red():
    from executive.review.render import log_diagram
    nodes = [{"name": "Survey", "class": "Selector", "parent": None, "leaf": False, "branch": None},
             {"name": "Emergencies", "class": "Selector", "parent": "Survey", "leaf": False, "branch": None},
             {"name": "LinkLost", "class": "LinkLost", "parent": "Emergencies", "leaf": True, "branch": "link_lost"},
             {"name": "battery_low", "class": "Sequence", "parent": "Emergencies", "leaf": False, "branch": None},
             {"name": "BatteryLow", "class": "BatteryLow", "parent": "battery_low", "leaf": True,
              "branch": "battery_low"},
             {"name": "ReturnToLaunch", "class": "ReturnToLaunch", "parent": "battery_low", "leaf": True,
              "branch": None},
             {"name": "Mission", "class": "Sequence", "parent": "Survey", "leaf": False, "branch": None},
             {"name": "PlanRoute", "class": "PlanRoute", "parent": "Mission", "leaf": True, "branch": None}]
    statuses = {"Survey": "FAILURE", "Emergencies": "FAILURE", "LinkLost": "FAILURE", "battery_low": "FAILURE",
                "BatteryLow": "FAILURE", "Mission": "FAILURE", "PlanRoute": "FAILURE"}
    lines = _node_statements(log_diagram(nodes, statuses).source)
    for quiet in ("Emergencies", "LinkLost", "battery_low", "BatteryLow"):
        assert "[not fired]" in lines[quiet] and "color=red " not in lines[quiet], lines[quiet]
    for failed in ("Survey", "Mission", "PlanRoute"):  # a real failure stays red
        assert "[FAILURE]" in lines[failed] and "color=red " in lines[failed], lines[failed]
    # The emergency that fired is drawn as it is.
    statuses.update(BatteryLow="SUCCESS", ReturnToLaunch="RUNNING", battery_low="RUNNING", Emergencies="RUNNING")
    lines = _node_statements(log_diagram(nodes, statuses).source)
    assert "[SUCCESS]" in lines["BatteryLow"] and "[not fired]" in lines["LinkLost"]
