"""Opening the link for a command, waiting for the autopilot to be ready, and for a transfer to end."""

from __future__ import annotations

import argparse
import dataclasses
import logging
import sys
import time
from typing import TYPE_CHECKING

from executive.cli.options import (
    key_of,
)
from executive.cli.paths import flight_log_path
from executive.flight.connect import open_link as open_link  # every command's way to an autopilot
from executive.flight.connect import wrong_autopilot as wrong_autopilot
from executive.mavlink.link_config import LinkConfig
from executive.mavlink.mission_download import MissionDownload
from executive.mavlink.mission_transfer import RefusedTransfer
from executive.mavlink.mission_upload import MissionUpload

if TYPE_CHECKING:  # the link (and pymavlink's mavutil, and numpy with it) loads only for commands that connect
    from executive.mavlink.link import MavlinkLink

log = logging.getLogger("bt_exec")


Transfer = MissionUpload | MissionDownload | RefusedTransfer


def link_config(mission: LinkConfig, args: argparse.Namespace) -> LinkConfig:
    """The mission's connection with what the command line overrides (--connect, --baud, --tlog, the key)."""
    tlog = getattr(args, "tlog", None)
    return dataclasses.replace(
        mission, url=getattr(args, "connect", None) or mission.url, baud=getattr(args, "baud", None) or mission.baud,
        streams=False, tlog=str(flight_log_path(tlog, suffix=".tlog")) if tlog else None, signing_key=key_of(args))


def open_for_transfer(args: argparse.Namespace) -> MavlinkLink | None:
    from executive.mavlink.link import LinkError
    try:
        return open_link(LinkConfig(url=args.connect, baud=args.baud, connect_timeout_s=args.connect_timeout,
                                    streams=False, signing_key=key_of(args)))
    except LinkError as exc:
        print(f"bt-exec: {exc}", file=sys.stderr)
        return None


def wait_ready(link: MavlinkLink, timeout_s: float, planned: bool) -> str | None:
    """Until the autopilot reports STANDBY and, for a mission ``planned`` from where it is, has a home and a
    position (executive.vehicle.readiness, as the flight's PlanRoute needs them), or ``timeout_s``; returns
    what is still missing, or None."""
    from executive.vehicle.readiness import not_plannable_reason
    end = time.monotonic() + timeout_s

    def missing() -> str | None:
        reason = not_plannable_reason(link.store.snapshot())
        if reason is None or planned:
            return reason
        return reason if reason.startswith(("no autopilot", "autopilot state")) else None

    reason = missing()
    if reason is not None:
        log.info("waiting up to %g s for the autopilot: %s", timeout_s, reason)
    while reason is not None and time.monotonic() < end:
        time.sleep(0.02)
        reason = missing()
    return reason


def finished(transfer: Transfer, what: str = "", bar: bool = False) -> Transfer:
    """Wait for a transfer the reader thread drives; its own timeouts bound the wait. With ``bar`` (stderr
    is a terminal) a progress bar is drawn while it runs."""
    from executive.review.watch import progress_bar
    shown = None
    while not transfer.finished:
        if bar and not isinstance(transfer, RefusedTransfer) and transfer.total:
            now = (transfer.done_items, transfer.total)
            if now != shown:
                sys.stderr.write(f"\r{what} {progress_bar(*now)}")
                sys.stderr.flush()
                shown = now
        time.sleep(0.005)
    if bar and not isinstance(transfer, RefusedTransfer) and transfer.total:
        sys.stderr.write(f"\r{what} {progress_bar(transfer.done_items, transfer.total)}\n")
    return transfer


def rounded(v: float | None) -> float | None:
    return None if v is None else round(v, 4)
