"""Output files named on the command line: checked before anything connects, never over an earlier flight's."""

from __future__ import annotations

import os
from pathlib import Path

from executive.flight.files import flight_log_path as flight_log_path  # named as a flight names its logs


def unwritable(path: str | Path, option_name: str) -> str | None:
    """Why an output file cannot be written where it is named, or None: checked before anything connects."""
    target = Path(path)
    folder = target.parent if not str(path).endswith("/") else target  # never made: a typo is no new folder
    if not folder.is_dir():
        return f"{option_name} {path}: no folder {folder}"
    if not os.access(folder, os.W_OK):
        return f"{option_name} {path}: cannot write in {folder}"
    if target.is_dir() and not str(path).endswith("/") and option_name not in ("--log", "--tlog"):
        return f"{option_name} {path}: is a folder; expected a file name"
    return None
