"""What a flight campaign and a fleet campaign share on the command line: whether the folder holds a campaign of
the same settings (to resume), and the engine the options ask for."""

from __future__ import annotations

import argparse
import json
import sys
from collections.abc import Callable, Iterable, Sequence
from pathlib import Path
from typing import Any


def resumable(folder: Path, about: dict[str, Any]) -> str | None:
    """Why ``folder`` cannot take this campaign (it holds one of other settings), or None."""
    settings = folder / "campaign-settings.json"
    if not settings.exists():
        return None
    try:
        before = json.loads(settings.read_text())
    except OSError as exc:
        return f"-o {folder}: cannot read campaign-settings.json: {exc.strerror or exc}"
    except ValueError:
        return f"-o {folder}: campaign-settings.json is not JSON"
    differ = [k for k in about if before.get(k) != about[k]]
    if differ:
        settings_then = ", ".join(f"{k} {before.get(k)!r}" for k in differ)
        return f"-o {folder} holds a campaign of other settings ({settings_then}): give another folder, or the same " \
               f"settings to resume it"
    return None


def settled(folder: Path, about: dict[str, Any]) -> bool:
    """``folder`` checked to take this campaign (:func:`resumable`) and its settings written, before anything
    flies; False (said on stderr) where it cannot: bad input."""
    problem = resumable(folder, about)
    if problem:
        print(f"bt-exec: {problem}", file=sys.stderr)
        return False
    try:  # before any flight: a folder that cannot be written is bad input, not a traceback after the first
        folder.mkdir(parents=True, exist_ok=True)
        (folder / "campaign-settings.json").write_text(json.dumps(about, indent=1) + "\n")
    except OSError as exc:
        print(f"bt-exec: -o {folder}: cannot write the campaign there: {exc.strerror or exc}", file=sys.stderr)
        return False
    return True


def to_fly(specs: Sequence[Any], folders: Sequence[Path], finished: Callable[[Path], dict[str, Any] | None],
           key: str, kind: str, folder: Path) -> tuple[list[dict[str, Any]], list[tuple[Any, Path]]]:
    """The records already flown into ``folders`` of the same spec (their ``key``: the spec as JSON), and each
    (spec, folder) left to fly; "resuming" said where some are flown."""
    records: list[dict[str, Any]] = []
    todo = []
    for spec, where in zip(specs, folders):
        done = finished(where)
        if done is not None and done[key] == json.loads(json.dumps(spec.as_json())):  # as read back: no tuples
            records.append(done)
        else:
            todo.append((spec, where))
    if records:
        print(f"resuming: {len(records)} of {len(specs)} {kind} already flown in {folder}", file=sys.stderr)
    return records, todo


def engine_or_said(args: argparse.Namespace) -> Any | None:
    """:func:`engine_of`, or None where it cannot be had (said on stderr: bad input)."""
    try:
        return engine_of(args)
    except RuntimeError as exc:
        print(f"bt-exec: {exc}", file=sys.stderr)
        return None


def engine_of(args: argparse.Namespace) -> Any:
    """The local pool of ``--workers``, or Ray (``--ray [ADDRESS]``). Raises RuntimeError without Ray."""
    from executive.campaign.engines import LocalPool, RayEngine
    if args.ray is None:
        return LocalPool(args.workers)
    return RayEngine(None if args.ray == "local" else args.ray, num_cpus=args.workers)


def flown_on(engine: Any, runs: Iterable[dict[str, Any]], records: list[dict[str, Any]],
             on_record: Callable[[dict[str, Any]], None], kind: str, total: int, folder: Path) -> bool:
    """Each record ``runs`` (the engine's results) gives kept in ``records``, then the engine closed; False when
    Ctrl-C stopped it (said, with how to resume: the same command)."""
    try:
        for record in runs:
            records.append(record)
            on_record(record)
    except KeyboardInterrupt:
        print(f"\nstopped: {len(records)} of {total} {kind} kept in {folder}; the same command resumes",
              file=sys.stderr)
        return False
    finally:
        close = getattr(engine, "close", None)
        if close is not None:
            close()
    return True
