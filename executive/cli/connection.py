"""Opening the link for a command, waiting for the autopilot to be ready, and for a transfer to end."""

from __future__ import annotations

import argparse
import dataclasses
import logging
import sys
import time
from typing import TYPE_CHECKING, Any

from executive.autopilots.identity import Autopilot
from executive.cli.options import (
    key_of,
)
from executive.cli.paths import flight_log_path
from executive.mavlink.link_config import LinkConfig
from executive.mavlink.mission_download import MissionDownload
from executive.mavlink.mission_transfer import RefusedTransfer
from executive.mavlink.mission_upload import MissionUpload
from executive.tree.loader.mission_file import Mission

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


def open_link(config: LinkConfig, stepped: Any = None) -> MavlinkLink:
    """The link, open, with an autopilot heard (raises LinkError). With ``stepped`` (a SteppedFlight) it has no
    reader thread: the flight's steps pump it."""
    from executive.mavlink.link import LinkError, MavlinkLink
    link = MavlinkLink(config)
    link.open(reader=stepped is None, port=None if stepped is None else stepped.port)
    connect_timeout_s = config.connect_timeout_s
    log.info("waiting up to %g s for an autopilot on %s", connect_timeout_s, config.url)
    if stepped is not None:
        stepped.attach(link)
    heard = stepped.until(link.discovered.is_set, connect_timeout_s) if stepped is not None \
        else link.wait_autopilot(connect_timeout_s)
    if not heard:
        counts, bad = link.signing_counts(), link.bad_frames
        link.close()
        why = counts.why_no_link() if counts is not None else None
        if why is None and bad:
            cause = (f"a wrong baud rate (--baud, {config.baud} now)" if config.is_serial
                     else "something other than a MAVLink 2 autopilot on that port")
            why = (f"{bad} bad frames: {cause}, or an autopilot that signs its messages "
                   f"(give its key with --signing-key)")
        raise LinkError(f"no autopilot heartbeat on {config.url} within {connect_timeout_s:g} s"
                        + (f": {why}" if why else ""), bad_frames=bad)
    return link


def open_for_transfer(args: argparse.Namespace) -> MavlinkLink | None:
    from executive.mavlink.link import LinkError
    try:
        return open_link(LinkConfig(url=args.connect, baud=args.baud, connect_timeout_s=args.connect_timeout,
                                    streams=False, signing_key=key_of(args)))
    except LinkError as exc:
        print(f"bt-exec: {exc}", file=sys.stderr)
        return None


def wrong_autopilot(mission: Mission, link: MavlinkLink) -> str | None:
    """Why this mission must not fly on the autopilot found (its ``autopilot:`` key), or None."""
    found = Autopilot.of(link.mav_autopilot)
    if mission.autopilot.accepts(found):
        return None
    return (f"{mission.path}: the mission is for {mission.autopilot} (autopilot: {mission.autopilot}), but the "
            f"autopilot found on {link.config.url} is {found} (sysid {link.target_system}); nothing was sent")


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
