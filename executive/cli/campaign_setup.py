"""What a flight campaign and a fleet campaign share on the command line: whether the folder holds a campaign of
the same settings (to resume), and the engine the options ask for."""

from __future__ import annotations

import argparse
import json
import sys
from collections.abc import Callable, Iterable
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
