"""How the coordinator waits and runs its jobs: threads on the machine's clock, or (a fleet on the stepped clock,
executive.campaign.stepped_fleet) actors of one scheduler that run one at a time on the simulated time.

The coordinator, its vehicles' polls and its re-allocations read time through executive.schema.clock and wait,
start jobs and lock through this module, so that the same code flies a fleet of processes over HTTP and a fleet
in one process, step by step, that repeats byte for byte.
"""

from __future__ import annotations

import threading
import time
from collections.abc import Callable, Iterable, Iterator
from concurrent.futures import Future, ThreadPoolExecutor
from contextlib import AbstractContextManager
from pathlib import Path
from typing import Any, Protocol, TypeVar

T = TypeVar("T")
R = TypeVar("R")


class Job(Protocol):
    def join(self) -> None: ...


class Jobs(Protocol):
    """What the coordinator's writes run on (a ThreadPoolExecutor's submit, map and shutdown)."""

    def submit(self, fn: Callable[[], Any]) -> Any: ...
    def map(self, fn: Callable[[T], R], items: Iterable[T]) -> Iterator[R]: ...
    def shutdown(self, wait: bool = True) -> None: ...


class Runtime(Protocol):
    def sleep(self, seconds: float) -> None: ...
    def wait(self, event: threading.Event, timeout_s: float) -> bool: ...
    def spawn(self, name: str, fn: Callable[[], Any]) -> Job: ...
    def lock(self) -> AbstractContextManager[Any]: ...
    def jobs(self, name: str) -> Jobs: ...
    def write_whole(self, path: Path, text: str) -> None: ...
    def read_midway(self) -> bool: ...


class Threads:
    """The machine's: threads, the machine's sleep, a thread pool for the writes."""

    def sleep(self, seconds: float) -> None:
        time.sleep(seconds)

    def wait(self, event: threading.Event, timeout_s: float) -> bool:
        return event.wait(timeout_s)

    def spawn(self, name: str, fn: Callable[[], Any]) -> Job:
        thread = threading.Thread(target=fn, name=name, daemon=True)
        thread.start()
        return thread

    def lock(self) -> AbstractContextManager[Any]:
        return threading.Lock()

    def jobs(self, name: str) -> Jobs:
        return _Pool(name)

    def write_whole(self, path: Path, text: str) -> None:
        """Written beside, then renamed over: a reader (a coordinator attaching) never sees half of it."""
        tmp = path.with_name(path.name + ".tmp")
        tmp.write_text(text)
        tmp.replace(path)

    def read_midway(self) -> bool:
        return True  # a coordinator attaching, the fleet page: any process may read the run folder any time


class _Pool:
    def __init__(self, name: str) -> None:
        self._pool = ThreadPoolExecutor(max_workers=8, thread_name_prefix=name)

    def submit(self, fn: Callable[[], Any]) -> Future[Any]:
        return self._pool.submit(fn)

    def map(self, fn: Callable[[T], R], items: Iterable[T]) -> Iterator[R]:
        return self._pool.map(fn, items)

    def shutdown(self, wait: bool = True) -> None:
        self._pool.shutdown(wait=wait)


_runtime: Runtime = Threads()


def use(runtime: Runtime) -> Runtime:
    """Make ``runtime`` the process's; returns the one it replaces."""
    global _runtime
    old, _runtime = _runtime, runtime
    return old


def sleep(seconds: float) -> None:
    _runtime.sleep(seconds)


def wait(event: threading.Event, timeout_s: float) -> bool:
    """Until ``event`` is set or ``timeout_s`` has passed; whether it was set."""
    return _runtime.wait(event, timeout_s)


def spawn(name: str, fn: Callable[[], Any]) -> Job:
    """``fn`` started beside the caller (a thread, or an actor of the stepped fleet's scheduler)."""
    return _runtime.spawn(name, fn)


def lock() -> AbstractContextManager[Any]:
    """A lock that a job may hold while it waits."""
    return _runtime.lock()


def jobs(name: str) -> Jobs:
    return _runtime.jobs(name)


def write_whole(path: Path, text: str) -> None:
    """``text`` as the whole of ``path``, as a reader in another thread or process must find it."""
    _runtime.write_whole(path, text)


def read_midway() -> bool:
    """Whether anything may read the run folder's state files before the fleet ends (a coordinator attaching,
    the fleet page); where nothing can, the coordinator's saves once a second are left out, its last kept."""
    return _runtime.read_midway()
