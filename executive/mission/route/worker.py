"""Route planning in a worker process, so the flight process keeps ticking and never loads numpy or pyproj."""

from __future__ import annotations

import os
import traceback
from collections.abc import Sequence
from typing import Any

import executive
from executive.mission.route.estimate import (
    RouteParameters,
    plan_pois,
)
from executive.mission.route.flown import in_flight_order
from executive.mission.route.solver import (
    RoutePlan,
)
from executive.schema.clock import stepped


def plan_to_file(source: str, target: str) -> None:
    """The worker's side: the arguments of :func:`plan_pois` from ``source``, its route (or the error) to
    ``target``, both pickled."""
    import pickle
    from pathlib import Path
    try:
        pois, start, p, keep_order, zones, home, landings = pickle.loads(Path(source).read_bytes())
        answer: tuple[str, Any] = ("ok", plan_pois(pois, start, p, keep_order, zones, home, landings)[1])
    except ValueError as exc:  # the mission's own problem (a point no leg reaches): its reason, no traceback
        answer = ("refused", str(exc))
    except Exception as exc:  # the worker reports every failure to the leaf, which fails with it
        answer = ("error", f"{type(exc).__name__}: {exc}\n{traceback.format_exc(limit=3)}")
    Path(target).write_bytes(pickle.dumps(answer))


class RoutePlanning:
    """:func:`plan_pois` running in a worker process (on the stepped clock: in this one, at once): a fresh
    interpreter (``python -c``), never a fork of the flight process (it has threads) nor multiprocessing's
    spawn (which re-imports the caller's main module).

    Arguments and answer go through files in a temporary folder, so neither side can block on a full pipe.
    ``done()`` does not block; ``result()`` returns what ``plan_pois`` returns (the PoIs given, in flight
    order, and the route) or raises ValueError with the reason the mission cannot be planned (a point no
    leg reaches), RuntimeError with the worker's error (and its traceback); ``cancel()`` stops the worker.
    """

    def __init__(self, pois: Sequence[Any], start: tuple[float, float], p: RouteParameters,
                 keep_order: bool = False, zones: Sequence[Any] = (), home: tuple[float, float] | None = None,
                 landings: Sequence[tuple[float, float]] = ()) -> None:
        import pickle
        import subprocess
        import sys
        import tempfile
        from pathlib import Path

        self._pois = list(pois)
        self._answer: tuple[str, Any] | None = None
        self._proc: subprocess.Popen[bytes] | None = None
        if stepped():  # a worker's own time would stand outside the flight's simulated one: plan here, at once
            try:
                self._answer = ("ok", plan_pois(self._pois, start, p, keep_order, zones, home, landings)[1])
            except ValueError as exc:
                self._answer = ("refused", str(exc))
            except Exception as exc:
                self._answer = ("error", f"{type(exc).__name__}: {exc}")
            return
        self._folder = tempfile.TemporaryDirectory(prefix="bt-exec-route-")
        source, self._target = Path(self._folder.name) / "in.pickle", Path(self._folder.name) / "out.pickle"
        source.write_bytes(pickle.dumps((self._pois, start, p, keep_order, tuple(zones), home, tuple(landings))))
        # The folder the flight process imported the executive from: the worker imports the same one.
        here = str(Path(executive.__file__).resolve().parent.parent)
        env = dict(os.environ, PYTHONPATH=os.pathsep.join(filter(None, (here, os.environ.get("PYTHONPATH")))))
        self._proc = subprocess.Popen(
            [sys.executable, "-c", "import sys; from executive.mission.route.worker import plan_to_file; "
             "plan_to_file(sys.argv[1], sys.argv[2])", str(source), str(self._target)],
            stdin=subprocess.DEVNULL, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL, env=env)

    def done(self) -> bool:
        if self._answer is not None or self._proc is None:
            return True
        if self._proc.poll() is not None:
            import pickle
            try:
                self._answer = pickle.loads(self._target.read_bytes())
            except (OSError, EOFError, pickle.UnpicklingError):
                self._answer = ("error", f"the planning process ended (exit code {self._proc.returncode}) "
                                         "without an answer")
            self._folder.cleanup()
        return self._answer is not None

    def result(self) -> tuple[list[Any], RoutePlan]:
        if not self.done() or self._answer is None:
            raise RuntimeError("the route is still being planned")
        kind, value = self._answer
        if kind == "refused":
            raise ValueError(value)
        if kind != "ok":
            raise RuntimeError(value)
        route: RoutePlan = value
        return in_flight_order(self._pois, route.order), route

    @property
    def pid(self) -> int:
        """The worker process's id (an operator's ``ps``, a test that kills it)."""
        return self._proc.pid if self._proc is not None else os.getpid()

    def cancel(self) -> None:
        if self._proc is None:
            return
        if self._proc.poll() is None:
            self._proc.kill()
            self._proc.wait(5)
        self._folder.cleanup()
