"""bt-exec setup-signing: give the autopilot a signing key, or remove it, and hear it sign."""

from __future__ import annotations

import argparse
import sys
import time
from typing import Any

from executive.cli.connection import (
    open_link,
)
from executive.cli.options import (
    BAUD_PORT,
    CONNECT_TIMEOUT_PORT,
    connection_url,
    signing_key_file,
    signing_option,
    verbosity,
)
from executive.schema.ports import option
from executive.tree.outcome import EXIT_ABORTED, EXIT_BAD_INPUT, EXIT_COMPLETED, EXIT_NO_LINK

NAME = "setup-signing"
SETUP_SIGNING_ATTEMPTS = 3


def add_parser(sub: Any) -> argparse.ArgumentParser:
    p: argparse.ArgumentParser = sub.add_parser(
        NAME, help="give the autopilot a MAVLink 2 signing key (SETUP_SIGNING), or remove it", allow_abbrev=False)
    p.add_argument("--connect", required=True, type=connection_url, metavar="URL",
                    help="pymavlink connection string: a link the autopilot trusts, such as USB")
    p.add_argument("--baud", type=option(BAUD_PORT), default=BAUD_PORT.default)
    p.add_argument("--connect-timeout", type=option(CONNECT_TIMEOUT_PORT), default=CONNECT_TIMEOUT_PORT.default,
                    metavar="S")
    signing_option(p)
    p.add_argument("--current-key", type=signing_key_file, metavar="FILE",
                    help="the key the autopilot has now, if it already signs")
    p.add_argument("--remove", action="store_true", help="remove the autopilot's key (SETUP_SIGNING of zeros)")
    verbosity(p)
    return p


def run(args: argparse.Namespace) -> int:
    """Give the autopilot a signing key (SETUP_SIGNING, as MAVProxy's ``signing setup``), or take it away, and
    see it sign with it. Done over a link the autopilot trusts (USB): the key crosses it in the clear."""
    from executive.mavlink.link import LinkError
    from executive.mavlink.link_config import LinkConfig
    from executive.mavlink.signing import setup_signing
    if args.remove == (args.signing_key is not None):
        print("bt-exec setup-signing: give --signing-key FILE (the new key) or --remove", file=sys.stderr)
        return EXIT_BAD_INPUT
    current = args.current_key.key if args.current_key is not None else None
    new = None if args.remove else args.signing_key.key
    try:
        link = open_link(LinkConfig(url=args.connect, baud=args.baud, connect_timeout_s=args.connect_timeout,
                                    streams=False, signing_key=current))
    except LinkError as exc:
        print(f"bt-exec: {exc}", file=sys.stderr)
        return EXIT_NO_LINK
    try:
        heard = False
        for _ in range(SETUP_SIGNING_ATTEMPTS):
            link.send(setup_signing(link.mav, link.target_system or 1, link.target_component or 1,
                                    new if new is not None else bytes(32)))
            time.sleep(0.2)  # the autopilot keeps the key before it hears us sign with it
            link.set_signing(new)
            before = link.messages_in
            end = time.monotonic() + args.connect_timeout / SETUP_SIGNING_ATTEMPTS
            # Only a message that verifies with the new key (or, removed, an unsigned one) is taken now.
            while time.monotonic() < end and link.messages_in <= before:
                time.sleep(0.05)
            heard = link.messages_in > before
            if heard:
                break
            link.set_signing(current)
        counts = link.signing_counts()
    finally:
        link.close()
    if not heard:
        print(f"bt-exec setup-signing: the autopilot on {args.connect} did not "
              + ("stop signing" if new is None else "sign with the new key")
              + (f" ({counts})" if counts else ""), file=sys.stderr)
        return EXIT_ABORTED
    print("signing removed: the autopilot sends unsigned messages" if new is None else
          f"signing set up: the autopilot signs with the key from {args.signing_key.path}"
          + (f" ({counts})" if counts else ""))
    return EXIT_COMPLETED


