"""Options several commands share: verbosity, signing, the connection, file formats."""

from __future__ import annotations

import argparse
import logging
import math
import sys
from typing import TYPE_CHECKING

from executive.mavlink.link_config import CONNECTION_PORTS, url_problem
from executive.schema.ports import option

if TYPE_CHECKING:  # the link (and pymavlink's mavutil, and numpy with it) loads only for commands that connect
    from executive.mavlink.signing import KeyFile


BAUD_PORT = next(p for p in CONNECTION_PORTS if p.name == "baud")


CONNECT_TIMEOUT_PORT = next(p for p in CONNECTION_PORTS if p.name == "connect_timeout_s")


def positive_seconds(text: str) -> float:
    """argparse's ``type`` for a duration in seconds: a finite number above 0 (exit 2 otherwise, before anything
    starts or connects)."""
    try:
        value = float(text)
    except ValueError:
        value = math.nan
    if not (0 < value < math.inf):
        raise argparse.ArgumentTypeError(f"expected seconds, a number above 0, not {text!r}")
    return value


def connection_url(text: str) -> str:
    """argparse's ``type`` for ``--connect``: what cannot be a connection is exit 2 with the forms expected (a
    serial device not there yet is taken: no link, exit 3, as it may appear)."""
    problem = url_problem(text)
    if problem:
        raise argparse.ArgumentTypeError(problem)
    return text


def verbosity(sp: argparse.ArgumentParser) -> None:
    sp.add_argument("-v", "--verbose", action="count", default=0, help="more log (-vv: debug)")
    sp.add_argument("-q", "--quiet", action="count", default=0, help="less log")


def connection_options(sp: argparse.ArgumentParser, connect_help: str = "pymavlink connection string") -> None:
    """--connect, --baud and --connect-timeout, for the commands that talk to an autopilot without a mission."""
    sp.add_argument("--connect", required=True, type=connection_url, metavar="URL", help=connect_help)
    sp.add_argument("--baud", type=option(BAUD_PORT), default=BAUD_PORT.default)
    sp.add_argument("--connect-timeout", type=option(CONNECT_TIMEOUT_PORT), default=CONNECT_TIMEOUT_PORT.default,
                    metavar="S", help="wait this long for the autopilot's HEARTBEAT [%(default)s]")


def signing_key_file(path: str) -> KeyFile:
    """argparse's ``type`` for a key file: read before anything connects; exit 2 with the file's problem."""
    from executive.mavlink.signing import KeyFile, SigningKeyError
    try:
        return KeyFile.read(path)
    except SigningKeyError as exc:
        raise argparse.ArgumentTypeError(str(exc)) from exc


def key_of(args: argparse.Namespace) -> bytes | None:
    given = getattr(args, "signing_key", None)
    return given.key if given is not None else None


def signing_option(sp: argparse.ArgumentParser) -> None:
    sp.add_argument("--signing-key", type=signing_key_file, metavar="FILE",
                    help="MAVLink 2 signing: a 32-byte key file, or a passphrase on one line (hashed with SHA-256 "
                         "as MAVProxy's `signing setup` does); everything sent is signed, and every incoming "
                         "message that is unsigned or does not verify is dropped and counted")


def formats() -> list[str]:
    from executive.mission.files import FORMATS
    return list(FORMATS)


def setup_logging(verbose: int, quiet: int) -> None:
    """stderr at the asked verbosity; the loggers themselves at INFO at least, so that the flight log's
    events (executive.tree.flight_log.EVENT_LOGGERS) are kept whatever stderr shows."""
    level = max(logging.DEBUG, logging.INFO - 10 * verbose + 10 * quiet)
    handler = logging.StreamHandler(sys.stderr)
    handler.setLevel(level)
    handler.setFormatter(logging.Formatter("%(asctime)s %(levelname)-7s %(name)s: %(message)s", "%H:%M:%S"))
    root = logging.getLogger()
    root.handlers[:] = [handler]
    root.setLevel(min(level, logging.INFO))
    # pymavlink's signing logs every new stream and every refused signature at INFO; the link counts them.
    logging.getLogger("pymavlink").setLevel(max(level, logging.WARNING))
