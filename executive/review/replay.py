"""A run's timeline rebuilt from its JSON-lines log (``bt-exec run --log``): what happened, in order.

Stages are the leaves of the tree (the header names them): started, done or
failed, with the leaf's feedback at that tick. Commands and their answers,
transfers, PoIs reached and emergencies are the events the loggers wrote into
the log. An emergency condition that finds nothing wrong is no event.
"""

from __future__ import annotations

import json
from collections.abc import Iterator
from dataclasses import asdict, dataclass
from pathlib import Path
from typing import Any

from executive.tree.flight_log import KIND_OF_LOGGER, stage_text


class ReplayError(Exception):
    """A file that is no bt-exec flight log; the message names the line."""


@dataclass(frozen=True)
class Event:
    t: float  # seconds since the start of the run
    tick: int
    kind: str  # stage | command | answer | transfer | emergency | progress | link | watch | result
    text: str
    node: str | None = None
    status: str | None = None

    def line(self) -> str:
        return f"{self.t:8.3f}  {self.kind:<9} {self.text}"


def records(path: Path) -> Iterator[tuple[int, dict[str, Any]]]:
    """Each line of a flight log, numbered; a last line cut short (a power cut mid-write) is left out."""
    try:
        lines = Path(path).read_text().splitlines()
    except (OSError, UnicodeDecodeError) as exc:
        raise ReplayError(f"{path}: cannot read: {getattr(exc, 'strerror', None) or exc}") from None
    for number, line in enumerate(lines, start=1):
        if not line.strip():
            continue
        try:
            record = json.loads(line)
        except ValueError:
            if number == len(lines) and number > 1:
                return
            raise ReplayError(f"{path}:{number}: not a JSON line of a bt-exec --log file") from None
        if not isinstance(record, dict) or "tick" not in record:
            raise ReplayError(f"{path}:{number}: a JSON line without 'tick': not a bt-exec --log file")
        yield number, record


def timeline(path: Path) -> tuple[dict[str, Any] | None, list[Event], dict[str, Any] | None]:
    """(the header, the events in order, the summary) of one flight log."""
    header, summary = None, None
    nodes: dict[str, dict[str, Any]] | None = None
    events: list[Event] = []
    for _, record in records(path):
        t, tick = float(record.get("t", 0.0)), int(record["tick"])
        if "header" in record:
            header = record["header"]
            nodes = {n["name"]: n for n in header.get("nodes", [])}
            continue
        feedback = record.get("feedback") or {}
        for name, status in (record.get("nodes") or {}).items():
            node = nodes.get(name) if nodes is not None else {"name": name, "leaf": True}
            text = stage_text(node, status, feedback.get(name)) if node is not None else None
            if text is not None:
                events.append(Event(t, tick, "stage", text, name, status))
        start = record.get("time")
        for e in record.get("events") or []:
            at = t if start is None else max(0.0, t - (float(start) - float(e.get("time", start))))
            events.append(Event(round(at, 3), tick, KIND_OF_LOGGER.get(e.get("logger", ""), "log"),
                                str(e.get("message", ""))))
        if "summary" in record:
            summary = record["summary"]
            events.append(Event(t, tick, "result", f"{summary.get('result')}: {summary.get('reason')} "
                                                   f"(exit {summary.get('exit_code')})"))
    events.sort(key=lambda e: (e.t, e.tick))
    return header, events, summary


def as_json(path: Path) -> dict[str, Any]:
    header, events, summary = timeline(path)
    return {"mission": header.get("mission") if header else None, "events": [asdict(e) for e in events],
            "summary": summary}
