"""The simulator's trace (``--trace FILE.jsonl``): every message in and out, and vehicle events."""

from __future__ import annotations

import json
import math
import threading
from typing import Any


class Trace:
    """JSON lines: every message in and out, and vehicle events."""

    def __init__(self, path: Any) -> None:
        self._f = open(path, "w", buffering=1) if path else None  # noqa: SIM115 (close())
        self._lock = threading.Lock()

    @property
    def on(self) -> bool:
        """Whether records are kept (a campaign's flights keep none: their tlog has every message)."""
        return self._f is not None

    def write(self, record: dict[str, Any]) -> None:
        if self._f is None:
            return
        with self._lock:
            self._f.write(json.dumps(record, default=_plain) + "\n")

    def close(self) -> None:
        if self._f is not None:
            self._f.close()


def _plain(v: Any) -> str:
    if isinstance(v, (bytes, bytearray)):
        return v.decode("utf-8", "replace")
    return str(v)


def fields_of(msg: Any) -> dict[str, Any]:
    d: dict[str, Any] = msg.to_dict()
    d.pop("mavpackettype", None)
    for k, v in d.items():
        if isinstance(v, float) and not math.isfinite(v):
            d[k] = None
    return d
