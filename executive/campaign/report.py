"""A campaign's report: ``campaign.json`` and ``campaign.html`` in its folder, from the flights' records.

Flights by outcome and by fault class, the reaction times and the charge left at landing as distributions, and
every violation with its flight's seed and the one command that flies that flight again.
"""

from __future__ import annotations

import html
import json
import statistics
from pathlib import Path
from typing import Any

from executive.campaign.invariants import RULES
from executive.campaign.schedule import UNSUPPORTED, FaultClass


def _outcome(record: dict[str, Any]) -> str:
    if record.get("error"):
        return "not flown"  # its autopilot did not start
    summary = record.get("summary") or {}
    return str(summary.get("result") or f"exit {record.get('exit_code')}")


def _reason(record: dict[str, Any]) -> str:
    if record.get("error"):
        return str(record["error"])
    summary = record.get("summary") or {}
    return str(summary.get("reason") or "no summary (the run ended without one)")


def _spread(values: list[float]) -> dict[str, float] | None:
    if not values:
        return None
    ordered = sorted(values)
    return {"n": len(ordered), "min": ordered[0], "median": round(statistics.median(ordered), 1),
            "p95": ordered[min(len(ordered) - 1, int(0.95 * len(ordered)))], "max": ordered[-1]}


def summarise(records: list[dict[str, Any]], about: dict[str, Any]) -> dict[str, Any]:
    """The campaign's JSON: ``about`` (mission, seed, engine, timing) and what its flights found."""
    records = sorted(records, key=lambda r: r["flight"]["number"])
    by_outcome: dict[str, int] = {}
    by_class: dict[str, dict[str, int]] = {c.value: {} for c in FaultClass}
    by_class["none"] = {}
    measures: dict[str, list[float]] = {}
    violations = []
    flights = []
    for r in records:
        outcome = _outcome(r)
        flights.append({"flight": r["flight"]["number"], "seed": r["flight"]["seed"],
                        "classes": r["flight"]["classes"], "outcome": outcome, "reason": _reason(r),
                        "rules": sorted({v["rule"] for v in r["violations"]})})
        by_outcome[outcome] = by_outcome.get(outcome, 0) + 1
        for cls in r["flight"]["classes"] or ["none"]:
            row = by_class[cls]
            row["flights"] = row.get("flights", 0) + 1
            row[outcome] = row.get(outcome, 0) + 1
            if r["violations"]:
                row["with violations"] = row.get("with violations", 0) + 1
        for name, value in (r.get("measures") or {}).items():
            measures.setdefault(name, []).append(float(value))
        for v in r["violations"]:
            violations.append({"flight": r["flight"]["number"], "seed": r["flight"]["seed"],
                               "classes": r["flight"]["classes"], "faults": r["flight"]["faults"], **v,
                               "command": r["command"], "folder": r["folder"]})
    rules = {rule: sum(1 for v in violations if v["rule"] == rule) for rule in RULES}
    return {**about, "flights": len(records), "by_outcome": by_outcome,
            "by_fault_class": {k: v for k, v in by_class.items() if v},
            "measures": {k: _spread(v) for k, v in sorted(measures.items())},
            "violations_by_rule": rules, "flights_with_violations": len({v["flight"] for v in violations}),
            "violations": violations, "by_flight": flights,
            "not_drawn": sorted(c.value for c in UNSUPPORTED.get(str(about.get("autopilot")), frozenset()))}


def write(folder: Path, report: dict[str, Any]) -> tuple[Path, Path]:
    data, page = folder / "campaign.json", folder / "campaign.html"
    data.write_text(json.dumps(report, indent=1) + "\n")
    page.write_text(_html(report))
    return data, page


def _table(head: list[str], rows: list[list[Any]]) -> str:
    cells = "".join(f"<th>{html.escape(str(h))}</th>" for h in head)
    body = "".join("<tr>" + "".join(f"<td>{html.escape(str(c))}</td>" for c in row) + "</tr>" for row in rows)
    return f"<table><tr>{cells}</tr>{body}</table>"


def _html(r: dict[str, Any]) -> str:
    outcomes = sorted({k for row in r["by_fault_class"].values() for k in row if k != "flights"})
    classes = _table(["fault class", "flights", *outcomes],
                     [[k, v.get("flights", 0), *(v.get(o, 0) for o in outcomes)]
                      for k, v in r["by_fault_class"].items()])
    measures = _table(["measure", "flights", "min", "median", "95th percentile", "max"],
                      [[k, v["n"], v["min"], v["median"], v["p95"], v["max"]] for k, v in r["measures"].items() if v])
    rules = _table(["rule", "violations"], [[k, v] for k, v in r["violations_by_rule"].items()])
    found = "".join(
        f"<li><b>{html.escape(v['rule'])}</b>, flight {v['flight']} (seed {v['seed']}; "
        f"{html.escape(', '.join(v['classes']) or 'no fault')}): {html.escape(v['detail'])}"
        f"<br><code>{html.escape(v['command'])}</code></li>" for v in r["violations"])
    found = f"<ol>{found}</ol>" if found else "<p>No flight broke a rule.</p>"
    flights = _table(["flight", "seed", "faults", "outcome", "reason", "rules broken"],
                     [[f["flight"], f["seed"], ", ".join(f["classes"]) or "no fault", f["outcome"], f["reason"],
                       ", ".join(f["rules"]) or "-"] for f in r.get("by_flight", ())])
    style = ("body{font:14px sans-serif;margin:2em;max-width:70em}table{border-collapse:collapse;margin:1em 0}"
             "td,th{border:1px solid #ccc;padding:.2em .6em;text-align:right}th{background:#eee}"
             "td:first-child,th:first-child{text-align:left}td:nth-child(n+3){text-align:left}"
             "code{font-size:12px}li{margin:.6em 0}")
    head = (f"<p>{r['flights']} flights of <b>{html.escape(str(r.get('mission')))}</b>, seed {r.get('seed')}, "
            f"faults {html.escape(str(r.get('faults')))}, on {html.escape(str(r.get('engine')))} "
            f"({r.get('workers')} workers): {r.get('wall_s')} s, {r.get('flights_per_min')} flights a minute. "
            f"Outcomes: {html.escape(', '.join(f'{k} {v}' for k, v in sorted(r['by_outcome'].items())))}. "
            f"Flights with a violation: {r['flights_with_violations']}.</p>")
    return (f"<!doctype html><meta charset=utf-8><title>bt-exec campaign</title><style>{style}</style>"
            f"<h1>bt-exec campaign</h1>{head}<h2>By fault class</h2>{classes}<h2>Reaction and charge</h2>"
            f"{measures}<h2>Rules</h2>{rules}<h2>Violations</h2>{found}<h2>Flights</h2>{flights}"
            f"<p>Fault classes {html.escape(str(r.get('autopilot')))} cannot take, never drawn: "
            f"{html.escape(', '.join(r['not_drawn']) or 'none')}.</p>\n")
