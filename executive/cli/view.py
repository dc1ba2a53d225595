"""bt-exec view: a finished flight in the live view's page, with a time slider (served, or saved as one file)."""

from __future__ import annotations

import argparse
import signal
import sys
import threading
from pathlib import Path
from types import FrameType
from typing import Any

from executive.api import DEFAULT_BIND
from executive.cli.options import verbosity
from executive.cli.paths import unwritable
from executive.tree.outcome import EXIT_BAD_INPUT, EXIT_COMPLETED

NAME = "view"


def add_parser(sub: Any) -> argparse.ArgumentParser:
    p: argparse.ArgumentParser = sub.add_parser(
        NAME, help="replay a flight's --log in the live view's page (a browser at the address it prints)",
        allow_abbrev=False)
    p.add_argument("log", metavar="LOG.jsonl")
    p.add_argument("--tlog", metavar="FILE.tlog", help="the flight's telemetry log, for the track at full rate")
    p.add_argument("--api", metavar="HOST:PORT|unix:PATH", default=DEFAULT_BIND,
                   help=f"where to serve the page (default {DEFAULT_BIND}; port 0: any free port); beyond "
                        "loopback it needs --api-token")
    p.add_argument("--api-token", metavar="FILE", help="a file holding the token that reads need")
    p.add_argument("--api-cert", metavar="CERT.pem", help="serve the page over TLS (HTTPS) with this certificate")
    p.add_argument("--api-key", metavar="KEY.pem", help="the certificate's private key (its owner's only)")
    p.add_argument("-o", "--output", metavar="FLIGHT.html",
                   help="write the page with the flight in it, one file that opens with no server, and exit")
    verbosity(p)
    return p


def run(args: argparse.Namespace) -> int:
    from executive.review.replay import ReplayError
    from executive.review.report import ReportError
    if args.output:
        problem = unwritable(args.output, "-o")
        if problem:
            print(f"bt-exec: {problem}", file=sys.stderr)
            return EXIT_BAD_INPUT
    try:
        from executive.api.recording import recording
        flight = recording(Path(args.log), Path(args.tlog) if args.tlog else None)
    except (ReplayError, ReportError) as exc:
        print(f"bt-exec: {exc}", file=sys.stderr)
        return EXIT_BAD_INPUT
    if not flight["frames"]:
        print(f"bt-exec: {args.log}: no tick in this flight log: nothing to replay", file=sys.stderr)
        return EXIT_BAD_INPUT
    if args.output:
        return _save(flight, Path(args.output))
    return _serve(flight, args)


def _save(flight: dict[str, Any], out: Path) -> int:
    from executive.api import page
    view = dict(flight["view"], mode="replay", writes=False, authorised=False,
                tree=page.tree_drawing(flight["diagram"]))
    out.write_text(page.standalone(view, {k: v for k, v in flight.items() if k != "diagram"}))
    print(f"{out}: the flight's page ({len(flight['frames'])} ticks), opens with no server")
    return EXIT_COMPLETED


def _serve(flight: dict[str, Any], args: argparse.Namespace) -> int:
    from executive.cli.run import api_problem
    problem = api_problem(args)
    if problem:
        print(f"bt-exec: {problem}", file=sys.stderr)
        return EXIT_BAD_INPUT
    from executive.api.server import ApiServer
    from executive.api.state import FlightState
    from executive.tree.requests import RequestInbox
    server = ApiServer(FlightState(flight["view"]["mission"]), RequestInbox(), args.api_bind, args.api_token_text,
                       recording=flight, tls=args.api_tls)
    try:
        url = server.start()
    except OSError as exc:
        print(f"bt-exec: --api {args.api}: {exc}", file=sys.stderr)
        return EXIT_BAD_INPUT
    done = threading.Event()

    def on_signal(signum: int, frame: FrameType | None) -> None:
        done.set()
    signal.signal(signal.SIGTERM, on_signal)
    signal.signal(signal.SIGINT, on_signal)
    print(f"replaying {args.log} ({len(flight['frames'])} ticks) at {url}/ (Ctrl-C ends it)", flush=True)
    done.wait()
    server.stop()
    return EXIT_COMPLETED
