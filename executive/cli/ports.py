"""bt-exec ports: the serial ports pyserial sees."""

from __future__ import annotations

import argparse
import json
from typing import Any

from executive.cli.options import (
    verbosity,
)
from executive.tree.outcome import EXIT_COMPLETED

NAME = "ports"


def add_parser(sub: Any) -> argparse.ArgumentParser:
    p: argparse.ArgumentParser = sub.add_parser(
        NAME, help="list the serial ports (to find the Pixhawk or the Pi's UART)", allow_abbrev=False)
    p.add_argument("--json", action="store_true", help="print them as one JSON list")
    verbosity(p)
    return p


def run(args: argparse.Namespace) -> int:
    """The serial ports pyserial sees, to find the Pixhawk (USB) or the Pi's UART."""
    from serial.tools import list_ports
    found = sorted(list_ports.comports(), key=lambda p: p.device)
    rows = [{"device": p.device, "description": p.description if p.description != "n/a" else "",
             "manufacturer": p.manufacturer, "product": p.product, "serial_number": p.serial_number,
             "vid": p.vid, "pid": p.pid} for p in found]
    if args.json:
        print(json.dumps(rows))
        return EXIT_COMPLETED
    if not rows:
        print("no serial ports found (a Pixhawk on USB is /dev/ttyACM0; the Pi's UART needs enable_uart=1)")
    for r in rows:
        extra = " ".join(str(v) for v in (r["manufacturer"], r["product"]) if v and v not in r["description"])
        print(f"{r['device']} — {r['description'] or 'no description'}" + (f" ({extra})" if extra else ""))
    return EXIT_COMPLETED
