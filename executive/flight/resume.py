"""What a flight log says was reached: the PoIs a resumed flight (``bt-exec run --resume LOG``) leaves out.

From the log's ``summary`` (``pois_done``: every PoI reached, numbered as in the file, a resumed flight's
earlier ones included); for a flight that never wrote one (killed, or a power cut), from its last logged
``progress`` and ``route``.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from typing import Any

from executive.mission.progress import numbers_in_file
from executive.schema.ports import Output
from executive.schema.yaml_source import Problems, SchemaError


@dataclass(frozen=True)
class Reached:
    log: Path
    mission: str
    pois_digest: str | None
    done: tuple[int, ...]  # PoI numbers as in the file (1-based)
    ended: bool  # the log has its summary


def read_reached(path: Path | str) -> Reached:
    """Raises :class:`Problems` (file:line) for a file that is no flight log."""
    from executive.review.replay import ReplayError, records
    path = Path(path)
    try:
        lines = [record for _, record in records(path)]
    except ReplayError as exc:
        where, _, message = str(exc).partition(": ")
        raise Problems([SchemaError(where, message)]) from None
    header = next((r["header"] for r in lines if isinstance(r.get("header"), dict)), None)
    if header is None:
        raise Problems([SchemaError(f"{path}:1", "no header line: not a bt-exec flight log (bt-exec run --log)")])
    summary = next((r["summary"] for r in reversed(lines) if isinstance(r.get("summary"), dict)), None)
    done = tuple(int(n) for n in summary.get("pois_done") or ()) if summary is not None else _from_ticks(lines, header)
    return Reached(path, str(header.get("mission")), header.get("pois_digest"), done, summary is not None)


def _from_ticks(records: list[dict[str, Any]], header: dict[str, Any]) -> tuple[int, ...]:
    progress: dict[str, Any] | None = None
    route: dict[str, Any] | None = None
    for r in records:
        board = r.get("blackboard") or {}
        progress = board.get(Output.PROGRESS) or progress
        route = board.get(Output.ROUTE) or route
    done = {int(n) for n in header.get("pois_done_before") or ()}
    if progress is None:
        return tuple(sorted(done))
    order = list(route["order"]) if route and route.get("order") else None
    done |= numbers_in_file([int(n) for n in progress.get("reached") or ()], order, header.get("poi_numbers"))
    return tuple(sorted(done))


def read_changed(folder: Path | str, mission: str) -> Any:
    """The newest flight log in ``folder`` of ``mission`` that ended without its summary (killed, a power cut in
    the air) after its mission changed in flight: its last plan, changes (PoIs reached in it counted done) and
    route (executive.mission.changes.ChangedFlight); None when there is none."""
    from executive.mission.changes import changed_from_log
    from executive.review.replay import ReplayError, records
    folder = Path(folder)
    if not folder.is_dir():
        return None
    for path in sorted(folder.glob("*.jsonl"), key=lambda p: p.stat().st_mtime, reverse=True)[:5]:
        try:
            lines = [record for _, record in records(path)]
        except (ReplayError, OSError):
            continue
        header = next((r["header"] for r in lines if isinstance(r.get("header"), dict)), None)
        if header is None or header.get("mission") != mission:
            continue
        if any(isinstance(r.get("summary"), dict) for r in lines):
            return None  # the newest flight of this mission ended as it should: nothing to attach to
        board: dict[str, Any] = {}
        for r in lines:
            board.update({k: v for k, v in (r.get("blackboard") or {}).items() if v is not None})
        changes = board.get(Output.MISSION_CHANGES)
        if not changes or not changes.get("history"):
            return None
        try:
            flight = changed_from_log(board[Output.MISSION_PLAN], changes, board[Output.ROUTE], str(path))
        except (KeyError, TypeError, ValueError):
            return None
        reached = set(flight.changes.reached_numbers((board.get(Output.PROGRESS) or {}).get("reached") or ()))
        from dataclasses import replace
        return replace(flight, changes=replace(flight.changes, done=tuple(sorted(reached))))
    return None
