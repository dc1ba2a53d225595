"""A fleet campaign's report: ``campaign.json`` and ``campaign.html`` in its folder, from the missions' records.

Missions by outcome and by fault class, the re-allocation times, the makespan flown against the plan and the
closest two airborne vehicles came, as distributions; every violation with its mission and the one command that
flies that mission again.
"""

from __future__ import annotations

import html
from typing import Any

from executive.campaign.fleet_invariants import RULES
from executive.campaign.report import _spread, _table


def _outcome(record: dict[str, Any]) -> str:
    summary = record.get("summary") or {}
    if not summary:
        return "no summary"
    return f"{summary.get('result')} (exit {summary.get('exit_code')})"


def _class_of(name: str) -> str:
    """``bravo:battery`` -> ``battery``; ``dropout:pilot`` and the fleet's classes as they are."""
    head, _, rest = name.partition(":")
    return name if head in ("dropout", "two_dropouts") or not rest else rest


def summarise(records: list[dict[str, Any]], about: dict[str, Any]) -> dict[str, Any]:
    records = sorted(records, key=lambda r: r["mission"]["number"])
    by_outcome: dict[str, int] = {}
    by_class: dict[str, dict[str, int]] = {}
    measures: dict[str, list[float]] = {"reallocation_s": [], "makespan_ratio": [], "min_separation_m": []}
    violations, missions = [], []
    for r in records:
        m = r["mission"]
        outcome = _outcome(r)
        by_outcome[outcome] = by_outcome.get(outcome, 0) + 1
        missions.append({"mission": m["number"], "vehicles": m["vehicles"], "classes": m["classes"],
                         "outcome": outcome, "rules": sorted({v["rule"] for v in r["violations"]})})
        for cls in sorted({_class_of(c) for c in m["classes"]}) or ["none"]:
            row = by_class.setdefault(cls, {})
            row["missions"] = row.get("missions", 0) + 1
            row[outcome] = row.get(outcome, 0) + 1
            if r["violations"]:
                row["with violations"] = row.get("with violations", 0) + 1
        got = r.get("measures") or {}
        measures["reallocation_s"] += [float(x) for x in got.get("reallocation_s") or ()]
        for name in ("makespan_ratio", "min_separation_m"):
            if got.get(name) is not None:
                measures[name].append(float(got[name]))
        for v in r["violations"]:
            violations.append({"mission": m["number"], "seed": m["seed"], "classes": m["classes"], **v,
                               "command": r["command"], "folder": r["folder"]})
    return {**about, "missions": len(records), "by_outcome": by_outcome, "by_fault_class": by_class,
            "measures": {k: _spread(v) for k, v in measures.items()},
            "violations_by_rule": {rule: sum(1 for v in violations if v["rule"] == rule) for rule in RULES},
            "missions_with_violations": len({v["mission"] for v in violations}),
            "violations": violations, "by_mission": missions}


def html_page(r: dict[str, Any]) -> str:
    outcomes = sorted({k for row in r["by_fault_class"].values() for k in row if k != "missions"})
    classes = _table(["fault class", "missions", *outcomes],
                     [[k, v.get("missions", 0), *(v.get(o, 0) for o in outcomes)]
                      for k, v in sorted(r["by_fault_class"].items())])
    names = {"reallocation_s": "re-allocation, drop-out to accepted (s, the coordinator's clock)",
             "makespan_ratio": "makespan flown / planned", "min_separation_m": "closest two airborne (m)"}
    measures = _table(["measure", "n", "min", "median", "95th percentile", "max"],
                      [[names.get(k, k), v["n"], v["min"], v["median"], v["p95"], v["max"]]
                       for k, v in r["measures"].items() if v])
    rules = _table(["rule", "violations"], [[k, v] for k, v in r["violations_by_rule"].items()])
    found = "".join(
        f"<li><b>{html.escape(v['rule'])}</b>, mission {v['mission']}"
        f"{' (' + html.escape(str(v['vehicle'])) + ')' if v.get('vehicle') else ''}"
        f"{'' if v.get('t') is None else ', t=' + str(v['t']) + ' s'}: {html.escape(v['detail'])}"
        f"<br><code>{html.escape(v['command'])}</code></li>" for v in r["violations"])
    found = f"<ol>{found}</ol>" if found else "<p>No mission broke a rule.</p>"
    missions = _table(["mission", "vehicles", "faults", "outcome", "rules broken"],
                      [[m["mission"], m["vehicles"], ", ".join(m["classes"]) or "no fault", m["outcome"],
                        ", ".join(m["rules"]) or "-"] for m in r["by_mission"]])
    style = ("body{font:14px sans-serif;margin:2em;max-width:70em}table{border-collapse:collapse;margin:1em 0}"
             "td,th{border:1px solid #ccc;padding:.2em .6em;text-align:right}th{background:#eee}"
             "td:first-child,th:first-child{text-align:left}td:nth-child(n+3){text-align:left}"
             "code{font-size:12px}li{margin:.6em 0}")
    head = (f"<p>{r['missions']} fleet missions of <b>{html.escape(str(r.get('fleet')))}</b>, seed {r.get('seed')}, "
            f"faults {html.escape(str(r.get('faults')))}, target {html.escape(str(r.get('target')))}, on "
            f"{html.escape(str(r.get('engine')))} ({r.get('workers')} workers): {r.get('wall_s')} s, "
            f"{r.get('missions_per_min')} missions a minute. Outcomes: "
            f"{html.escape(', '.join(f'{k} {v}' for k, v in sorted(r['by_outcome'].items())))}. "
            f"Missions with a violation: {r['missions_with_violations']}.</p>")
    return (f"<!doctype html><meta charset=utf-8><title>bt-exec fleet campaign</title><style>{style}</style>"
            f"<h1>bt-exec fleet campaign</h1>{head}<h2>By fault class</h2>{classes}<h2>Measures</h2>{measures}"
            f"<h2>Rules</h2>{rules}<h2>Violations</h2>{found}<h2>Missions</h2>{missions}\n")
