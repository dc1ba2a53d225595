"""The link of a flight (or of a command that connects): open, an autopilot heard, and the right one."""

from __future__ import annotations

import logging
from typing import TYPE_CHECKING, Any

from executive.autopilots.identity import Autopilot
from executive.flight.mission_file import Mission
from executive.mavlink.link_config import LinkConfig

if TYPE_CHECKING:  # the link (and pymavlink's mavutil, and numpy with it) loads only for commands that connect
    from executive.mavlink.link import MavlinkLink

log = logging.getLogger("bt_exec")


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


def wrong_autopilot(mission: Mission, link: MavlinkLink) -> str | None:
    """Why this mission must not fly on the autopilot found (its ``autopilot:`` key), or None."""
    found = Autopilot.of(link.mav_autopilot)
    if mission.autopilot.accepts(found):
        return None
    return (f"{mission.path}: the mission is for {mission.autopilot} (autopilot: {mission.autopilot}), but the "
            f"autopilot found on {link.config.url} is {found} (sysid {link.target_system}); nothing was sent")


