"""``python -m bench page [--check]``: docs/performance.md, written from the benchmarks' records.

The page is its frame (``bench/page_frame.md``: what each benchmark measures, its goal, what the figures say) with
``{{written}}`` replaced by the line saying so, each ``{{table ID}}`` by the rows the records in ``bench/results/``
hold for that table, and ``{{latest}}`` by each benchmark's latest run as it recorded itself (``bench.common.save``).
``--check`` writes nothing and exits 1 if the page is not what the records make (tests/test_performance_page.py).

A record ``bench/results/NAME.json`` is ``{"benchmark": NAME, "records": [...]}``, oldest first. A run saved by
the benchmark has ``when``, ``machine``, ``commit``, ``load`` (the load average over 1, 5 and 15 minutes),
``quick``, ``figures`` and ``notes``. A record written by hand has ``carried_over`` (figures the page gave before
the records began: where they come from) or ``by_hand`` (figures measured outside a benchmark's run: how), ``when``
as the figures were dated (null if they were not), ``machine``, ``commit`` and ``load`` where known, and
``tables``: ``[{"table": ID, "rows": [[cell, ...], ...]}]``, each row with the cells of :data:`TABLES` [ID].
"""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path
from typing import Any

from bench.common import RESULTS, load_records

ROOT = Path(__file__).resolve().parent.parent
FRAME = Path(__file__).resolve().parent / "page_frame.md"
PAGE = ROOT / "docs" / "performance.md"
HEADER = ("<!-- Written by `python -m bench page` from bench/results/*.json and bench/page_frame.md; do not edit: "
          "tests/test_performance_page.py holds this page to the command's output. -->\n")

# Each table's columns; the first is the benchmarks' own, with when each row was measured added.
TABLES = {
    "benchmarks": ["benchmark", "bt-exec", "peer", "ratio", "goal"],
    "campaign": ["engine", "flights a minute", "CPU a flight", "violations"],
    "campaign-cpu": ["where", "share"],
    "px4-sitl": ["what", "figure"],
    "arducopter-sitl": ["what", "figure"],
}
DATED = {"benchmarks"}
MORE = 300  # characters of a figure's other values shown
# The order the benchmarks' rows are given in; records of any other name follow, by name.
ORDER = ("upload", "reaction", "load", "api", "startup", "parse", "fleet", "fleet_stepped", "dropouts", "survey",
         "route", "links", "soak", "campaign", "sitl")


def records(results: Path = RESULTS) -> dict[str, list[dict[str, Any]]]:
    """Every benchmark's records, by name, in the page's order."""
    found = {p.stem: load_records(p) for p in sorted(results.glob("*.json"))}
    return {name: found[name] for name in sorted(found, key=lambda n: (ORDER.index(n) if n in ORDER else len(ORDER),
                                                                         n))}


def _cell(text: Any) -> str:
    return str(text).replace("|", "\\|").replace("\n", " ")


def _markdown(columns: list[str], rows: list[list[str]]) -> str:
    lines = ["| " + " | ".join(columns) + " |", "|" + "---|" * len(columns)]
    return "\n".join(lines + ["| " + " | ".join(_cell(c) for c in row) + " |" for row in rows])


def _when(record: dict[str, Any]) -> str:
    when = record.get("when") or "not dated"
    if record.get("carried_over"):
        return f"{when}, carried over"
    return f"{when}, by hand" if record.get("by_hand") else str(when)


def table(table_id: str, by_name: dict[str, list[dict[str, Any]]]) -> str:
    """The markdown table ``table_id``, its rows from every record that has some, in order."""
    columns = TABLES[table_id] + (["measured"] if table_id in DATED else [])
    rows = []
    for recs in by_name.values():
        for record in recs:
            for t in record.get("tables", []):
                if t["table"] != table_id:
                    continue
                for row in t["rows"]:
                    if len(row) != len(TABLES[table_id]):
                        raise ValueError(f"a {table_id} row has {len(row)} cells, not {len(TABLES[table_id])}: {row}")
                    rows.append([*row, _when(record)] if table_id in DATED else list(row))
    return _markdown(columns, rows)


def _amount(seconds: float) -> str:
    if seconds < 1e-3:
        return f"{seconds * 1e6:.3g} µs"
    if seconds < 1:
        return f"{seconds * 1e3:.3g} ms"
    return f"{seconds:.4g} s"


def _extra(value: Any) -> str:
    if isinstance(value, float):
        return f"{value:.4g}"
    if isinstance(value, list) and all(isinstance(v, float) for v in value):
        return "[" + ", ".join(f"{v:.4g}" for v in value) + "]"
    return json.dumps(value, ensure_ascii=False) if isinstance(value, dict | list) else str(value)


def _figure_row(figure: dict[str, Any]) -> list[str]:
    more = "; ".join(f"{k} {_extra(v)}" for k, v in figure.get("extra", {}).items() if v is not None)
    if len(more) > MORE:
        more = more[:MORE] + " … (the record has the rest)"
    if figure.get("error"):
        return [figure["case"], figure["contender"], f"failed: {figure['error']}", "", "", "", more]
    seconds = figure.get("seconds") or []
    if not seconds:
        return [figure["case"], figure["contender"], "", "", "", "0", more]
    return [figure["case"], figure["contender"], _amount(figure["median"]), _amount(min(seconds)),
            _amount(max(seconds)), str(len(seconds)), more]


def latest(by_name: dict[str, list[dict[str, Any]]], described: dict[str, str]) -> str:
    """Each benchmark's latest run as it recorded itself (its latest full run, if it has one), and the benchmarks
    with no such run yet."""
    out, never = [], []
    for name in described:
        runs = [r for r in by_name.get(name, []) if not (r.get("carried_over") or r.get("by_hand"))]
        if not runs:
            never.append(f"`{name}`")
            continue
        run = ([r for r in runs if not r.get("quick")] or runs)[-1]  # a full run over a later quick one
        load = "/".join(f"{x:g}" for x in run["load"]) if run.get("load") else "not recorded"
        how = f"`python -m bench {name}{' --quick' if run.get('quick') else ''}`"
        out.append(f"### {name}\n\n{how} ({described[name]}) on {run['when']}, commit {run.get('commit') or 'unknown'}"
                   f", {run['machine']}, load {load} (1, 5 and 15 minutes)"
                   + (" (quick: tiny sizes, once; not comparable to a full run)" if run.get("quick") else "")
                   + ".\n\n" + _markdown(["case", "contender", "median", "min", "max", "runs", "more"],
                                         [_figure_row(f) for f in run["figures"]]))
        if run.get("notes"):
            out[-1] += "\n\n" + "\n".join(f"- {_cell(n)}" for n in run["notes"][:10])
    if never:
        out.append("Not run since the records began (their figures above are carried over): " + ", ".join(never)
                   + ".")
    return "\n\n".join(out)


def page(results: Path = RESULTS, frame: Path = FRAME) -> str:
    """The page the records in ``results`` make with ``frame``."""
    from bench.__main__ import BENCHMARKS
    by_name = records(results)
    out: list[str] = []
    for line in frame.read_text().splitlines(keepends=True):
        marker = line.strip()
        if marker == "{{written}}":
            out.append(HEADER)
        elif marker.startswith("{{table ") and marker.endswith("}}"):
            out.append(table(marker[8:-2].strip(), by_name) + "\n")
        elif marker == "{{latest}}":
            out.append(latest(by_name, BENCHMARKS) + "\n")
        else:
            out.append(line)
    return "".join(out)


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(prog="python -m bench page", description=__doc__,
                                formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--check", action="store_true", help="write nothing; exit 1 if the page is not what it would be")
    p.add_argument("--results", type=Path, default=RESULTS, help=f"the records' folder [{RESULTS}]")
    p.add_argument("--out", type=Path, default=PAGE, help=f"the page [{PAGE}]")
    args = p.parse_args(argv)
    text = page(args.results)
    if args.check:
        if not args.out.exists() or args.out.read_text() != text:
            print(f"{args.out} is not what the records make: run python -m bench page", file=sys.stderr)
            return 1
        return 0
    args.out.write_text(text)
    print(f"wrote {args.out}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
