"""``python -m bench [NAME ...] [--quick] [--runs N] [--peer URL]``: every benchmark, or the ones named.

Each run is appended to the benchmark's record, ``bench/results/NAME.json``; ``python -m bench page`` then writes
docs/performance.md from the records (bench/page.py).

Run with the project's venv (``.venv/bin/python -m bench``) after README's install; the upload comparison needs
the test extra (MAVSDK), the route one the bench extra (elkai). ``--quick`` runs tiny sizes once, for CI, so that
the benchmarks do not rot; no benchmark asserts on a time.
"""

from __future__ import annotations

import argparse
import importlib
import sys
import traceback

BENCHMARKS = {
    "upload": "mission upload: bt-exec vs MAVSDK's MissionRaw vs a plain pymavlink loop, on each peer",
    "startup": "bt-exec check and --help against the import floor",
    "route": "PlanRoute's best against the exact optimum and LKH (elkai)",
    "survey": "the flagship survey's wall time on the simulator",
    "load": "CPU and peak RSS flying the survey at ~450 messages/s, against a bare pymavlink reader",
    "reaction": "critical battery in flight to the executive's LAND, stamped at the simulator (p50/p99)",
    "parse": "the link's reader path, messages per second",
    "links": "uploads under loss and outages, and a flight through an outage, each trial judged (simulator)",
    "soak": "30 surveys back to back in one process: every one completes; threads, fds, RSS and heap stay flat",
    "api": "the onboard API's cost to the tick and the CPU, a client on it, against the flight without it",
    "campaign": "random-fault surveys on the stepped clock: flights a minute and CPU a flight, local pool and Ray",
    "fleet": "a fleet's allocation (OR-Tools): its time and makespan against the 60 s search and one vehicle",
    "dropouts": "real drop-outs in bt-exec fleet --sim flights, event to the survivors' accepted change (p50/p99)",
    "fleet_stepped": "fleet missions on the stepped clock in one process: CPU a mission; a large fleet's costs",
}
NEEDS = {"upload": ["pymavlink", "mavsdk", "executive"], "startup": ["executive"],
         "route": ["numpy", "pyproj", "elkai", "executive"], "survey": ["executive"], "reaction": ["executive"],
         "load": ["executive"], "parse": ["executive"], "links": ["executive"], "soak": ["executive"],
         "api": ["aiohttp", "executive"], "campaign": ["executive"],
         "fleet": ["ortools", "executive"], "dropouts": ["ortools", "aiohttp", "executive"],
         "fleet_stepped": ["ortools", "executive"]}
INSTALL = {"mavsdk": ".venv/bin/pip install -e '.[test]'", "elkai": ".venv/bin/pip install -e '.[bench]'",
           "ortools": ".venv/bin/pip install -e '.[fleet]'"}


def missing(name: str) -> list[str]:
    out = []
    for module in NEEDS[name]:
        try:
            importlib.import_module(module)
        except ImportError:
            out.append(module)
    return out


def main(argv: list[str] | None = None) -> int:
    argv = sys.argv[1:] if argv is None else argv
    if argv[:1] == ["page"]:
        from bench.page import main as page
        return page(argv[1:])
    p = argparse.ArgumentParser(prog="python -m bench", description=__doc__,
                                formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("names", nargs="*", metavar="NAME",
                   help=", ".join(BENCHMARKS) + "; or page: write docs/performance.md from the records")
    p.add_argument("--quick", action="store_true", help="tiny sizes, one run each (CI)")
    p.add_argument("--runs", type=int, default=5, help="runs per contender, alternated [5]")
    p.add_argument("--peer", action="append", default=[], metavar="URL",
                   help="also upload to this autopilot (a pymavlink connection string)")
    args = p.parse_args(argv)
    names = args.names or list(BENCHMARKS)
    unknown = [n for n in names if n not in BENCHMARKS]
    if unknown:
        print(f"python -m bench: unknown benchmark {', '.join(unknown)}; choose from {', '.join(BENCHMARKS)}",
              file=sys.stderr)
        return 2
    from bench import common
    common.QUICK = args.quick
    code = 0
    for name in names:
        absent = missing(name)
        if absent:
            how = "; ".join(sorted({INSTALL.get(m, ".venv/bin/pip install -e .") for m in absent}))
            print(f"{name}: skipped, {', '.join(absent)} not importable by {sys.executable} ({how})")
            code = 1
            continue
        try:
            module = importlib.import_module(f"bench.{name}")
            print(module.run(quick=args.quick, runs=1 if args.quick else args.runs, peers=args.peer))
        except Exception:  # one benchmark's failure is said and the others still run; never a silent pass
            print(f"{name}: failed\n{traceback.format_exc()}", file=sys.stderr)
            print(f"{name}: failed (the traceback is on stderr)")
            code = 1
        print(flush=True)
    return code


if __name__ == "__main__":
    sys.exit(main())
