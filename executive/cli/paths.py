"""Output files named on the command line: checked before anything connects, never over an earlier flight's."""

from __future__ import annotations

import os
import time
from pathlib import Path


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


def flight_log_path(given: str, now: float | None = None, suffix: str = ".jsonl") -> Path:
    """Where this flight's JSON-lines log goes; never over an earlier flight's.

    ``{time}`` in the name is the start time (``flight-{time}.jsonl``); a folder
    (it must exist: :func:`unwritable` says so first) gets ``flight-TIME.jsonl``; a file
    that exists already is kept and the new log goes beside it as ``NAME-TIME.jsonl``.
    """
    stamp = time.strftime("%Y%m%d-%H%M%S", time.localtime(now))
    path = Path(given.replace("{time}", stamp))
    if given.endswith("/") or path.is_dir():
        path = path / f"flight-{stamp}{suffix}"
    if path.exists():
        path = path.with_name(f"{path.stem}-{stamp}{path.suffix}")
    n = 1
    while path.exists():  # two flights in one second
        n += 1
        path = path.with_name(f"{path.stem.rsplit('.', 1)[0]}.{n}{path.suffix}")
    return path
