"""Many flights and a coordinator on one stepped clock, in one process, one at a time: a fleet that repeats.

Each flight (executive.flight.flight.Flight, as ``bt-exec run`` flies it), the coordinator and each of its jobs
runs in a greenlet of its own, an *actor*, and only one runs at a time: it holds the baton until it waits
(:meth:`Scheduler.until`, which the runner's waits between ticks, the link's connect and the coordinator's sleeps
are made of), and then hands it back. Between passes the scheduler moves the clock on one step and lets each
simulated autopilot fly and each link take what arrived (the steps of executive.campaign.stepped). In a pass every
actor whose wait is over runs once, in the order they were started, so the same fleet runs the same, message for
message. The baton is a greenlet switch (under a microsecond), not a hand-off between threads (some 30 us of CPU
and two wake-ups of the kernel's each, tens of thousands of them in a fleet mission); every actor runs in the
thread that runs the scheduler.

py_trees keeps one blackboard for the process: each flight's is put in place while it runs. Each flight's log
handlers take only the records of the flight in hand (executive.tree.flight_log.flight_in_hand).
"""

from __future__ import annotations

import logging
import math
import threading
import time
from collections.abc import Callable, Iterable, Iterator
from contextlib import contextmanager
from pathlib import Path
from typing import Any, TypeVar

import py_trees

try:
    from greenlet import greenlet
except ImportError:
    raise ImportError("a fleet on the stepped clock needs greenlet: pip install 'bt-exec[fleet]' "
                      "(or .venv/bin/pip install greenlet)") from None

from executive.schema.clock import SteppedClock

log = logging.getLogger("bt_exec.fleet")

T = TypeVar("T")
R = TypeVar("R")
BOARD = ("storage", "metadata", "clients", "activity_stream")


class Killed(BaseException):
    """Raised in an actor stopped dead (``kill -9``) at its next wait, so that its greenlet ends."""


class Actor:
    """One greenlet of the fleet's, run only when the scheduler hands it the baton."""

    def __init__(self, name: str, fn: Callable[[], Any], owner: object = None, board: bool = False) -> None:
        self.name, self.fn, self.owner = name, fn, owner
        self.board: dict[str, Any] | None = (
            {"storage": {}, "metadata": {}, "clients": {}, "activity_stream": None} if board else None)
        self.glet: greenlet | None = None
        self.done: Callable[[], bool] = lambda: False
        self.end = 0.0
        self.woken = False
        self.started = False
        self.finished = False
        self.killed = False
        self.ran_at = -1  # the pass it last ran in
        self.error: BaseException | None = None
        self.cpu_s = 0.0

    def join(self) -> None:
        """From another actor: wait until this one has ended."""
        scheduler = _running
        assert scheduler is not None
        scheduler.until(lambda: self.finished, math.inf)


class _Lock:
    """A lock an actor may hold while it waits: the others wait for it by steps, never on a thread's lock."""

    def __init__(self, scheduler: Scheduler) -> None:
        self._scheduler = scheduler
        self.held = False

    def __enter__(self) -> None:
        self._scheduler.until(lambda: not self.held, math.inf)
        self.held = True

    def __exit__(self, *exc: Any) -> None:
        self.held = False


class _Jobs:
    """The coordinator's writes: each submitted job an actor of its own; ``map`` one after the other."""

    def __init__(self, scheduler: Scheduler, name: str) -> None:
        self._scheduler, self._name = scheduler, name
        self._actors: list[Actor] = []

    def submit(self, fn: Callable[[], Any]) -> Actor:
        actor = self._scheduler.spawn(self._name, fn)
        self._actors.append(actor)
        return actor

    def map(self, fn: Callable[[T], R], items: Iterable[T]) -> Iterator[R]:
        return iter([fn(x) for x in items])

    def shutdown(self, wait: bool = True) -> None:
        if wait and _running is not None and _running.current is not None:
            for actor in self._actors:
                actor.join()


_running: Scheduler | None = None


class Scheduler:
    """The actors, the clock and what each step does (``on_step``, each a callable run between passes)."""

    def __init__(self, clock: SteppedClock, step_s: float) -> None:
        self.clock, self.step_s = clock, step_s
        self.actors: list[Actor] = []
        self._live: list[Actor] = []  # the actors not yet finished, in the order they were started
        self.current: Actor | None = None
        self.owner: object = None  # the flight in hand (its log records are its own)
        self.on_step: list[Callable[[], None]] = []
        self.passes = 0
        self._home: greenlet | None = None  # the scheduler's own greenlet, which every wait switches back to
        self._unwritten: dict[Path, str] = {}
        self.saves_read_midway = True
        # Each actor's CPU (Actor.cpu_s), for a bench: two reads of the thread's CPU clock a resume, a system call
        # each (about 5 % of a fleet campaign's CPU), so only where asked for.
        self.counts_cpu = False
        self._board_of: Actor | None = None  # whose blackboard py_trees' Blackboard holds now (None: nobody's)

    # -- the runtime the coordinator uses (executive.fleet.runtime.Runtime) ---------------------------------
    def sleep(self, seconds: float) -> None:
        self.until(lambda: False, seconds)

    def wait(self, event: threading.Event, timeout_s: float) -> bool:
        return self.until(event.is_set, timeout_s)

    def spawn(self, name: str, fn: Callable[[], Any], owner: object = None, board: bool = False) -> Actor:
        """``fn`` as a new actor; it first runs in this pass (if started from an actor) or the next."""
        actor = Actor(name, fn, owner, board)
        actor.glet = greenlet(lambda: self._main(actor))
        self.actors.append(actor)
        self._live.append(actor)
        return actor

    def lock(self) -> _Lock:
        return _Lock(self)

    def jobs(self, name: str) -> _Jobs:
        return _Jobs(self, name)

    def write_whole(self, path: Path, text: str) -> None:
        """Kept in memory until :meth:`flush`: while the fleet flies only a coordinator attaching reads these
        files, after the one it replaces was stopped dead (and its last saves flushed). On ext4 each truncating
        write waits for the last one's pages to reach the disk: some 2 ms a save, twice a simulated second."""
        self._unwritten[path] = text

    def read_midway(self) -> bool:
        """Whether a coordinator may attach to the run folder before the end (a stepped fleet whose coordinator
        is stopped and started again: ``saves_read_midway``); nothing else reads it while the fleet flies."""
        return self.saves_read_midway

    def flush(self) -> None:
        """Every file :meth:`write_whole` was given, as last given, onto the disk."""
        for path, text in self._unwritten.items():
            path.write_text(text)
        self._unwritten.clear()

    # -- an actor's side -----------------------------------------------------
    def until(self, done: Callable[[], bool], timeout_s: float) -> bool:
        """From an actor: wait by steps until ``done()`` or ``timeout_s`` simulated seconds have passed; whether
        it was done (the steps of executive.campaign.stepped.SteppedFlight.until)."""
        actor = self.current
        if actor is None or actor.glet is not greenlet.getcurrent():
            raise RuntimeError("Scheduler.until outside an actor of the fleet")
        if actor.killed:
            raise Killed(actor.name)
        if done():
            return True
        actor.done, actor.end = done, self.clock.now + timeout_s - 1e-9
        self._hand_back(actor)
        if actor.killed:
            raise Killed(actor.name)
        return actor.woken

    def _hand_back(self, actor: Actor) -> None:
        if actor.board is not None:
            actor.board = {k: getattr(py_trees.blackboard.Blackboard, k) for k in BOARD}
            self._board_of = actor
        assert self._home is not None
        self._home.switch()

    def _main(self, actor: Actor) -> None:
        try:
            if not actor.killed:
                actor.fn()
        except Killed:
            pass
        except BaseException as exc:  # an actor's bug: logged, and the fleet goes on
            actor.error = exc
            log.exception("%s failed", actor.name)
        finally:
            actor.finished = True

    # -- the scheduler's side ------------------------------------------------
    def _resume(self, actor: Actor) -> None:
        self.current, self.owner = actor, actor.owner
        if actor.board is not None:
            self._install(actor)
        actor.started, actor.ran_at = True, self.passes
        assert actor.glet is not None
        self._home = greenlet.getcurrent()
        actor.glet.parent = self._home  # where it goes once it ends (it may have been spawned by another actor)
        if self.counts_cpu:  # what it cost the machine: a bench's figure, never logged
            began = time.thread_time()
            actor.glet.switch()
            actor.cpu_s += time.thread_time() - began
        else:
            actor.glet.switch()
        self.current, self.owner = None, None

    def _install(self, actor: Actor) -> None:
        """``actor``'s blackboard into py_trees' Blackboard, unless it is there already."""
        if self._board_of is not actor:
            assert actor.board is not None
            for k, v in actor.board.items():
                setattr(py_trees.blackboard.Blackboard, k, v)
            self._board_of = actor

    @contextmanager
    def held_by(self, actor: Actor | None) -> Iterator[None]:
        """``actor``'s blackboard and log records in place, for a call into its flight from another actor."""
        if actor is None or actor.board is None:
            yield
            return
        owner, self.owner = self.owner, actor.owner
        running = self.current
        if running is None or running.board is None or running is actor:
            # Between passes, or from an actor without a blackboard (the coordinator): nobody's blackboard is
            # to be kept, so this one stays in place until another is needed.
            self._install(actor)
            try:
                yield
            finally:
                self.owner = owner
            return
        saved = {k: getattr(py_trees.blackboard.Blackboard, k) for k in BOARD}
        self._install(actor)
        try:
            yield
        finally:
            for k, v in saved.items():
                setattr(py_trees.blackboard.Blackboard, k, v)
            self._board_of = running
            self.owner = owner

    def stepping(self, actor: Actor | None, step: Callable[[float], None], seconds: float) -> None:
        """``step(seconds)`` between passes, ``actor``'s blackboard and log records in place (as
        :meth:`held_by`, without a context manager's cost: it runs for each vehicle at each step)."""
        if actor is None or actor.board is None:
            step(seconds)
            return
        owner, self.owner = self.owner, actor.owner
        self._install(actor)
        try:
            step(seconds)
        finally:
            self.owner = owner

    def kill(self, actor: Actor) -> None:
        """Stop ``actor`` dead (between passes): it runs no more of its own; Killed ends its greenlet."""
        actor.killed = True
        if actor.started and not actor.finished:
            self._resume(actor)

    def run_pass(self) -> None:
        """Every actor whose wait is over runs once, in the order they were started (new ones too)."""
        live, now, passes = self._live, self.clock.now, self.passes
        i = 0
        ended = False
        while i < len(live):
            actor = live[i]
            i += 1
            if actor.finished:
                ended = True
                continue
            if actor.ran_at == passes:
                continue
            if not actor.started:
                self._resume(actor)
                continue
            woken = actor.done()
            if woken or now >= actor.end:
                actor.woken = woken
                self._resume(actor)
            ended = ended or actor.finished
        if ended:  # the coordinator's finished jobs (a hundred a mission) are not walked again every pass
            self._live = [a for a in self._live if not a.finished]
        self.passes += 1

    def step(self) -> None:
        self.clock.advance(self.step_s)
        for hook in self.on_step:
            hook()

    def run(self, finished: Callable[[], bool]) -> None:
        """Passes and steps until ``finished()`` (checked after each pass)."""
        global _running
        _running = self
        try:
            while True:
                self.run_pass()
                if finished():
                    return
                self.step()
        finally:
            _running = None

    def close(self) -> None:
        """Every actor still waiting ended (Killed): no thread is left behind; every file written."""
        for actor in list(self.actors):
            if not actor.finished:
                self.kill(actor)
        self.flush()
