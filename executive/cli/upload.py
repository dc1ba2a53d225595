"""bt-exec upload: a mission or a file uploaded, then read back and compared."""

from __future__ import annotations

import argparse
import json
import logging
import sys
import time
from pathlib import Path
from typing import Any

from executive.cli.connection import (
    open_for_transfer,
    rounded,
    wait_ready,
    wrong_autopilot,
)
from executive.cli.fence_transfer import fence_to_upload, upload_fence
from executive.cli.flight import items_for, planned_from_here, upload_document
from executive.cli.inputs import leaves, report_problems
from executive.cli.options import (
    connection_options,
    formats,
    signing_option,
    verbosity,
)
from executive.flight.mission_file import load_mission
from executive.mavlink.mission_transfer import DEFAULT_TIMEOUTS, TIMEOUT_PORTS
from executive.schema.ports import Port, option
from executive.schema.yaml_source import Problems
from executive.tree.outcome import EXIT_ABORTED, EXIT_BAD_INPUT, EXIT_COMPLETED, EXIT_NO_LINK
from executive.vehicle.mavlink_vehicle import Vehicle
from executive.vehicle.upload_and_verify import UploadAndVerify, UploadOutcome

log = logging.getLogger("bt_exec")


NAME = "upload"
ALTITUDE_PORT = Port("altitude_m", float, 30.0, "altitude above home", minimum=1.0, maximum=10000.0)
STANDBY_TIMEOUT_PORT = Port("standby_timeout_s", float, 10.0, "wait for standby, home and position", minimum=0.0,
                            maximum=3600.0)
TIMEOUTS = {port.name: port for port in TIMEOUT_PORTS}


def add_parser(sub: Any) -> argparse.ArgumentParser:
    p: argparse.ArgumentParser = sub.add_parser(NAME, help="upload a mission and read it back", allow_abbrev=False)
    p.add_argument("file", help="mission YAML, or a PoI or mission file of any format (bt-exec show)")
    p.add_argument("--altitude", type=option(ALTITUDE_PORT), default=ALTITUDE_PORT.default,
                   help="for a PoI file: altitude (m) above home [30]")
    p.add_argument("--format", default="auto", choices=tuple(formats()),
                   help="for a file that is not a mission YAML: its format [auto]")
    p.add_argument("--use", choices=("pois", "mission"),  # PoiUse's values; PoiUse is imported when the command runs
                   help="for a mission file: upload its items as they are (mission, the default) "
                        "or build a mission over its waypoints (pois)")
    p.add_argument("--fence", metavar="FILE", help="upload this file's fence (a .plan's geoFence, a WPL's fence "
                   "rows) instead of the mission's own")
    p.add_argument("--rally", metavar="FILE", help="upload this file's rally points instead of the mission's own")
    p.add_argument("--no-verify", dest="verify", action="store_false", help="skip the read-back")
    p.add_argument("--timeout", type=option(TIMEOUTS["timeout_s"]), default=DEFAULT_TIMEOUTS.timeout_s,
                   help="protocol timeout (s) [%(default)s]")
    p.add_argument("--item-timeout", type=option(TIMEOUTS["item_timeout_s"]),
                   default=DEFAULT_TIMEOUTS.item_timeout_s, help="per-item timeout (s) [%(default)s]")
    p.add_argument("--retries", type=option(TIMEOUTS["retries"]), default=DEFAULT_TIMEOUTS.retries,
                   help="retries [%(default)s]")
    p.add_argument("--standby-timeout", type=option(STANDBY_TIMEOUT_PORT), default=10.0, metavar="S",
                   help="wait this long for the autopilot to report standby (and, for a mission planned from "
                        "where it is, its home and position) before sending [10]")
    connection_options(p)
    signing_option(p)
    p.add_argument("--json", action="store_true", help="print the result as one JSON object")
    verbosity(p)
    return p


def run(args: argparse.Namespace) -> int:
    from executive.mavlink.mission_transfer import TransferTimeouts
    from executive.mission.files.checks import Limits, check_document
    path = Path(args.file)
    mission = None
    # The whole mission validates before anything is sent.
    try:
        if path.suffix in (".yaml", ".yml"):
            mission = load_mission(path, leaves())
            source: Any = mission
        else:
            source = upload_document(path, args)
            if fence_only(source):  # a fence or rally file (a .plan of geoFence only, WPL fence rows): those alone
                return _upload_fence_only(source, args)
            errors, notes = check_document(source, args.use, Limits(altitude_m=args.altitude))
            for note in notes:
                log.info("note: %s", note)
            if errors:
                raise Problems(errors)
        fence = fence_to_upload(source, args.fence, args.rally)
    except Problems as exc:
        return report_problems(exc)
    link = open_for_transfer(args)
    if link is None:
        return EXIT_NO_LINK
    wrong = wrong_autopilot(mission, link) if mission is not None else None
    if wrong:
        link.close()
        print(f"bt-exec: {wrong}", file=sys.stderr)
        return EXIT_BAD_INPUT
    link.request_streams()
    try:
        vehicle = Vehicle(link)
        planned = planned_from_here(source, args)
        missing = wait_ready(link, args.standby_timeout, planned)
        if missing is not None and planned:
            print(f"bt-exec: {missing} after {args.standby_timeout:g} s: nothing was uploaded (the mission is planned "
                  f"from home, and held to its distance and battery checks; --standby-timeout to wait longer)",
                  file=sys.stderr)
            return EXIT_ABORTED
        if missing is not None:
            log.warning("%s after %g s; uploading anyway", missing, args.standby_timeout)
        try:
            items = items_for(source, vehicle, link.store.snapshot(), args)
        except ValueError as exc:
            print(f"{path}: {exc}", file=sys.stderr)
            return EXIT_BAD_INPUT
        timeouts = TransferTimeouts(args.timeout, args.item_timeout, args.retries)
        outcome = _upload_and_verify(UploadAndVerify(vehicle, items, timeouts, args.verify),
                                     bar=sys.stderr.isatty() and not args.json)
        report = outcome.report
        assert report is not None  # this command is in control: something was sent
        out: dict[str, Any] = {"result": str(report.result), "items": report.items, "items_sent": report.items_sent,
                               "seconds": rounded(report.seconds), "verified": report.verified,
                               "verify_s": rounded(report.verify_s)}
        if report.refusals:  # transient refusals, each answered with a fresh upload
            out["refusals"] = [str(r) for r in report.refusals]
        if outcome.verify_error:
            out["verify_error"] = outcome.verify_error
        elif report.detail:
            out["note" if outcome.ok else "detail"] = report.detail
        if outcome.ok:
            out.update(upload_fence(vehicle, fence, timeouts, args.verify))
    finally:
        link.close()
    if args.json:
        print(json.dumps(out))
    elif outcome.ok or report.items_sent == report.items:
        print(f"upload {out['result']}: {out['items']} items in {out['seconds']} s"
              + (f", verified in {out['verify_s']} s" if out["verified"] else "")
              + (f"; {outcome.verify_error}" if outcome.verify_error else "")
              + (f"; sent again after {', '.join(out['refusals'])}" if report.refusals else ""))
    elif not report.items_sent:
        why = outcome.message.partition("; ")[2]  # why it was not sent again
        print(f"upload {out['result']}: refused at MISSION_COUNT ({out['items']} items), none sent"
              + (f"; {why}" if why else ""))
    else:
        print(f"upload {out['result']}: {report.items_sent} of {out['items']} items sent before it ended, "
              f"in {out['seconds']} s")
    lists: dict[str, Any] = {name: out[name] for name in ("fence", "rally") if name in out}
    if not args.json:
        _print_lists(lists)
    return EXIT_COMPLETED if outcome.ok and _lists_ok(lists) else EXIT_ABORTED


def _print_lists(lists: dict[str, Any]) -> None:
    for name, entry in lists.items():
        said = entry.get("detail") or entry.get("note")
        print(f"{name} {entry['result']}: {entry['items']} items" + (", verified" if entry.get("verified") else "")
              + (f"; {said}" if said else ""))


def _lists_ok(lists: dict[str, Any]) -> bool:
    return all(entry["result"] in ("accepted", "not_sent") for entry in lists.values())


def fence_only(document: Any) -> bool:
    """A mission file with no items but a fence or rally points: what ``upload`` sends is those."""
    return bool(document.is_mission and not document.items and (document.fence or document.rally))


def _upload_fence_only(document: Any, args: argparse.Namespace) -> int:
    """The file's fence and rally points (and ``--fence`` / ``--rally``), each uploaded and read back; the
    mission on board is left as it is."""
    from executive.mavlink.mission_transfer import TransferTimeouts
    try:
        fence = fence_to_upload(document, args.fence, args.rally)
    except Problems as exc:
        return report_problems(exc)
    link = open_for_transfer(args)
    if link is None:
        return EXIT_NO_LINK
    link.request_streams()
    try:
        missing = wait_ready(link, args.standby_timeout, False)
        if missing is not None:
            log.warning("%s after %g s; uploading anyway", missing, args.standby_timeout)
        lists = upload_fence(Vehicle(link), fence, TransferTimeouts(args.timeout, args.item_timeout, args.retries),
                             args.verify)
    finally:
        link.close()
    out: dict[str, Any] = {"result": "not_sent", "items": 0, "items_sent": 0, "seconds": None, "verified": False,
                           "note": "no mission items: the fence and rally points only", **lists}
    if args.json:
        print(json.dumps(out))
    else:
        _print_lists(lists)
    return EXIT_COMPLETED if _lists_ok(lists) else EXIT_ABORTED


def _upload_and_verify(policy: UploadAndVerify, bar: bool) -> UploadOutcome:
    """Until the policy's transfers end (their own timeouts bound the wait), with a progress bar for each on a
    terminal: the upload's, ended at its last count, then the read-back's."""
    from executive.review.watch import progress_bar
    drawing: Any = None  # the transfer whose bar is on the line
    shown: tuple[int, int] | None = None

    def draw(transfer: Any, end: str = "") -> None:
        label = "read-back" if transfer is policy.download else "upload"
        sys.stderr.write(f"\r{label} {progress_bar(transfer.done_items, transfer.total)}{end}")
        sys.stderr.flush()

    while True:
        outcome = policy.poll()
        transfer = policy.transfer
        if bar and drawing is not None and transfer is not drawing:
            draw(drawing, "\n")  # the upload as it ended, before the read-back's bar
            drawing, shown = None, None
        if bar and transfer.total and (transfer.done_items, transfer.total) != shown:
            draw(transfer)
            drawing, shown = transfer, (transfer.done_items, transfer.total)
        if outcome is not None:
            if bar and drawing is not None:
                draw(drawing, "\n")
            return outcome
        time.sleep(0.005)
