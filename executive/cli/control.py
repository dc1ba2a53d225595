"""bt-exec poi add|skip, pause, resume, abort, input: requests to a flying bt-exec through its onboard API.

Each prints the API's answer (accepted, refused with the reason, or still pending) and exits 0 when accepted, 1
when refused or still pending, 2 for bad input, 3 when no API answers.
"""

from __future__ import annotations

import argparse
import json
import os
import sys
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

from executive.api import DEFAULT_BIND
from executive.api.fields import PAUSE_FOR_S
from executive.cli.options import verbosity
from executive.mission.types import END_ACTIONS, EndAction
from executive.tree.outcome import EXIT_ABORTED, EXIT_BAD_INPUT, EXIT_COMPLETED, EXIT_NO_LINK

DEFAULT_API = f"http://{DEFAULT_BIND}"


def _common(p: argparse.ArgumentParser) -> None:
    p.add_argument("--api", default=os.environ.get("BTEXEC_API", DEFAULT_API), metavar="URL",
                   help=f"the onboard API (http://HOST:PORT or unix:PATH; $BTEXEC_API, else {DEFAULT_API})")
    p.add_argument("--api-token", default=os.environ.get("BTEXEC_API_TOKEN"), metavar="FILE",
                   help="the API's token file (writes need it; $BTEXEC_API_TOKEN)")
    p.add_argument("--api-ca", default=os.environ.get("BTEXEC_API_CA"), metavar="FILE",
                   help="an https:// API's certificate is verified against this CA file ($BTEXEC_API_CA)")
    p.add_argument("--api-fingerprint", default=os.environ.get("BTEXEC_API_FINGERPRINT"), metavar="FP",
                   help="or pinned: its SHA-256 fingerprint, sha256:AB:CD:... as bt-exec api-cert prints it "
                        "($BTEXEC_API_FINGERPRINT)")
    p.add_argument("--wait", type=float, default=None, metavar="S",
                   help="how long the API waits for the tree's verdict (default 5 s, at most 30)")
    p.add_argument("--json", action="store_true", help="print the API's answer as JSON")
    verbosity(p)


def _client(args: argparse.Namespace) -> Any:
    from executive.api.client import ApiClient
    return ApiClient(args.api, token_file=args.api_token, ca_file=args.api_ca, fingerprint=args.api_fingerprint)


def _answered(args: argparse.Namespace, call: Callable[[Any], Any]) -> int:
    from executive.api.client import ApiError
    try:
        client = _client(args)
    except OSError as exc:  # the token file
        print(f"bt-exec: --api-token {args.api_token}: {exc.strerror or exc}", file=sys.stderr)
        return EXIT_BAD_INPUT
    except ValueError as exc:  # a CA or a fingerprint that is none, or given for an http:// API
        print(f"bt-exec: {exc}", file=sys.stderr)
        return EXIT_BAD_INPUT
    try:
        answer = call(client)
    except ApiError as exc:
        print(f"bt-exec: {exc}", file=sys.stderr)
        return EXIT_BAD_INPUT if exc.status == 400 else EXIT_NO_LINK if exc.status is None else EXIT_ABORTED
    if args.json:
        print(json.dumps(answer.body))
    else:
        print(f"request {answer.body.get('id')} {answer.verdict}" + (f": {answer.reason}" if answer.reason else ""))
    return EXIT_COMPLETED if answer.accepted else EXIT_ABORTED


@dataclass(frozen=True)
class Command:
    """One command of the CLI (the shape of executive.cli's command modules: NAME, add_parser, run)."""

    NAME: str
    help: str
    arguments: Callable[[argparse.ArgumentParser], None]
    call: Callable[[argparse.Namespace], Callable[[Any], Any]]

    def add_parser(self, sub: Any) -> argparse.ArgumentParser:
        p: argparse.ArgumentParser = sub.add_parser(self.NAME, help=self.help, allow_abbrev=False)
        self.arguments(p)
        _common(p)
        return p

    def run(self, args: argparse.Namespace) -> int:
        problem = _local_problem(args)
        if problem:  # bad input is exit 2 without asking the API, running or not
            print(f"bt-exec: {problem}", file=sys.stderr)
            return EXIT_BAD_INPUT
        return _answered(args, self.call(args))


# The options of `poi add` by the API's field names (executive.api.fields.parse_poi).
_POI_OPTIONS = {"lat": "--lat", "lon": "--lon", "alt": "--alt", "hold_s": "--hold", "name": "--name"}


def _local_problem(args: argparse.Namespace) -> str | None:
    """What the API would answer 400 to, found here with the API's own checks: --wait, --for, a PoI's fields."""
    from executive.api.fields import MAX_WAIT_S, BadField, number, parse_poi, pause_for
    try:
        number({"wait_s": args.wait}, "wait_s", "", 0, MAX_WAIT_S)
        if getattr(args, "for_s", None) is not None:
            pause_for({"for_s": args.for_s})
        if getattr(args, "action", None) == "add":
            parse_poi({field: getattr(args, field) for field in (*_POI_OPTIONS, "photo")
                       if getattr(args, field) is not None})
    except BadField as exc:
        option = {"wait_s": "--wait", "for_s": "--for", **_POI_OPTIONS}.get(exc.field, exc.field)
        return f"{option}: {str(exc).split(': ', 1)[1]}"
    return None


def _poi_arguments(p: argparse.ArgumentParser) -> None:
    sub = p.add_subparsers(dest="action", metavar="add|skip", required=True)
    add = sub.add_parser("add", help="add a PoI to the flight (the rest of the route is planned again)")
    add.add_argument("--lat", type=float, required=True)
    add.add_argument("--lon", type=float, required=True)
    add.add_argument("--alt", type=float, help="metres above home (default: the mission's)")
    add.add_argument("--hold", type=float, dest="hold_s", metavar="S", help="hover this long there")
    add.add_argument("--photo", action="store_true", default=None, help="take a photo there")
    add.add_argument("--name")
    _common(add)
    skip = sub.add_parser("skip", help="leave out a PoI not yet flown")
    skip.add_argument("number", type=int, help="the PoI's number, as the summary numbers them")
    _common(skip)


def _poi_call(args: argparse.Namespace) -> Callable[[Any], Any]:
    if args.action == "skip":
        return lambda api: api.skip(args.number, args.wait)
    return lambda api: api.add_poi(args.lat, args.lon, args.alt, args.hold_s, args.photo, args.name, args.wait)


def _abort_arguments(p: argparse.ArgumentParser) -> None:
    p.add_argument("--action", choices=END_ACTIONS, default=EndAction.RTL.value,
                   help="come home (default) or land here")


def _input_arguments(p: argparse.ArgumentParser) -> None:
    p.add_argument("name", help="an input the tree declares (inputs:)")
    p.add_argument("value", help="its value, as JSON (true, 3, 0.8, \"nadir\")")


def _pause_arguments(p: argparse.ArgumentParser) -> None:
    lo, hi = PAUSE_FOR_S
    p.add_argument("--for", dest="for_s", type=float, default=None, metavar="S",
                   help=f"a lease: resume by itself after S seconds ({lo:g} to {hi:g}) unless paused again "
                        f"(default: held until resume)")


def _resume_arguments(p: argparse.ArgumentParser) -> None:
    p.add_argument("--all", action="store_true",
                   help="end every hold, the fleet coordinator's too (default: the operator's own pause)")


def _input_call(args: argparse.Namespace) -> Callable[[Any], Any]:
    try:
        value = json.loads(args.value)
    except ValueError:
        value = args.value  # a bare word is a string
    return lambda api: api.set_input(args.name, value, args.wait)


COMMANDS = (
    Command("poi", "add a PoI to a flying mission, or skip one (through its --api)", _poi_arguments, _poi_call),
    Command("pause", "hold where it is (ArduCopter BRAKE, PX4 HOLD) until resume (or --for S)", _pause_arguments,
            lambda a: lambda api: api.pause(a.wait, a.for_s)),
    Command("resume", "back to the mission at the item it left (once no other hold is left: --all ends them all)",
            _resume_arguments, lambda a: lambda api: api.resume(a.wait, every=a.all)),
    Command("abort", "end the mission: RTL, or LAND where it is", _abort_arguments,
            lambda a: lambda api: api.abort(a.action, a.wait)),
    Command("input", "set an input the tree declares (a detector's target_seen)", _input_arguments, _input_call),
)
