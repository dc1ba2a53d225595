"""A flight's log files: named from what the command line gave, never over an earlier flight's."""

from __future__ import annotations

import time
from pathlib import Path


def flight_log_path(given: str, now: float | None = None, suffix: str = ".jsonl") -> Path:
    """Where this flight's JSON-lines log goes; never over an earlier flight's.

    ``{time}`` in the name is the start time (``flight-{time}.jsonl``); a folder
    (it must exist: executive.cli.paths.unwritable says so first) gets ``flight-TIME.jsonl``; a file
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
