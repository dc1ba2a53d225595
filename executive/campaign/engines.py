"""Where a campaign's flights run: a local pool of worker processes (the default, no extra dependency), or Ray
(on this machine, or a running cluster), which comes with the ``campaign`` extra.

Both run the same function, :func:`fly_one`, on a flight's spec; each flight is flown on the stepped clock in
the worker's own process. Results come back as flights finish. A Ray worker may be another machine: there the
flight is flown into a folder of its own, and its files come back with its record to be written into the
campaign's folder here.

Both engines also ``map`` any such function (a fleet mission's, say): ``function(*args, folder=DIR)`` returns
its record, having written its files into DIR; on a cluster it is given a folder of its own on its node
(:func:`in_folder`) and its files come back into DIR here.
"""

from __future__ import annotations

import json
import tempfile
from concurrent.futures import FIRST_COMPLETED, Future, ProcessPoolExecutor, wait
from multiprocessing import get_context
from pathlib import Path
from typing import Any, Callable, Iterator, Sequence

from executive.campaign.flight import RESULT, CampaignMission, Target, fly
from executive.campaign.schedule import FlightSpec

KEPT = ("mission.yaml", "pois.csv", "flight.jsonl", "flight.tlog", "stderr.txt", "sitl-faults.jsonl", "result.json")


def fly_one(mission: CampaignMission, spec: FlightSpec, folder: str | None, personality: str = "ardupilot",
            target: Target | None = None) -> dict[str, Any]:
    """One flight into ``folder`` (None: a temporary folder, its files returned in the record's ``files``)."""
    if folder is not None:
        return fly(mission, spec, Path(folder), personality, target)
    with tempfile.TemporaryDirectory(prefix="bt-exec-flight-") as tmp:
        record = fly(mission, spec, Path(tmp), personality, target)
        record["files"] = {name: (Path(tmp) / name).read_bytes() for name in KEPT if (Path(tmp) / name).exists()}
        return record


Job = tuple[tuple[Any, ...], Path]  # a function's arguments, and the folder it writes into


def in_folder(function: Callable[..., dict[str, Any]], args: tuple[Any, ...], folder: str | None,
              kept: Sequence[str] | None = None) -> dict[str, Any]:
    """``function(*args, folder=folder)``; with ``folder`` None, into a temporary folder whose files (those
    ``kept`` names, by their path in it; None: every file) come back in the record's ``files``."""
    if folder is not None:
        return function(*args, folder=folder)
    with tempfile.TemporaryDirectory(prefix="bt-exec-job-") as tmp:
        record = function(*args, folder=tmp)
        root = Path(tmp)
        names = kept if kept is not None else [str(p.relative_to(root)) for p in root.rglob("*") if p.is_file()]
        record["files"] = {name: (root / name).read_bytes() for name in names if (root / name).is_file()}
        record["node_folder"] = tmp
        return record


def landed(record: dict[str, Any], folder: Path) -> dict[str, Any]:
    """A record whose files came back from another node: written into ``folder``, its paths made ours."""
    files = record.pop("files", None)
    if files is None:
        return record
    folder.mkdir(parents=True, exist_ok=True)
    for name, data in files.items():
        (folder / name).parent.mkdir(parents=True, exist_ok=True)
        (folder / name).write_bytes(data)
    there = record.pop("node_folder", None)
    if there:
        record = json.loads(json.dumps(record, default=str).replace(json.dumps(there)[1:-1], str(folder)))
    return record


class LocalPool:
    """``workers`` processes on this machine (spawned: a fresh interpreter each, never a fork of this one)."""

    name = "local pool"

    def __init__(self, workers: int) -> None:
        self.workers = workers

    def run(self, mission: CampaignMission, specs: list[FlightSpec], folders: list[Path],
            personality: str = "ardupilot", target: Target | None = None) -> Iterator[dict[str, Any]]:
        with ProcessPoolExecutor(self.workers, mp_context=get_context("spawn")) as pool:
            pending: set[Future[dict[str, Any]]] = set()
            queue = list(zip(specs, folders))
            while queue or pending:
                while queue and len(pending) < 2 * self.workers:
                    spec, folder = queue.pop(0)
                    pending.add(pool.submit(fly_one, mission, spec, str(folder), personality, target))
                done, pending = wait(pending, return_when=FIRST_COMPLETED)
                for future in done:
                    yield future.result()

    def map(self, function: Callable[..., dict[str, Any]], jobs: Sequence[Job],
            kept: Sequence[str] | None = None) -> Iterator[tuple[Path, dict[str, Any]]]:
        """``function(*args, folder=FOLDER)`` for each job, ``workers`` at once; (folder, record) as each ends."""
        with ProcessPoolExecutor(self.workers, mp_context=get_context("spawn")) as pool:
            where = {pool.submit(in_folder, function, args, str(folder), kept): folder for args, folder in jobs}
            pending = set(where)
            while pending:
                done, pending = wait(pending, return_when=FIRST_COMPLETED)
                for future in done:
                    yield where[future], future.result()


class RayEngine:
    """Ray: ``address`` None starts Ray on this machine (``num_cpus`` of it), else joins that cluster
    (``ray start --head`` on one machine, ``ray start --address HEAD:6379`` on the others)."""

    name = "Ray"

    def __init__(self, address: str | None, num_cpus: int | None = None) -> None:
        try:
            import ray
        except ImportError:
            raise RuntimeError("--ray needs Ray: .venv/bin/pip install -e '.[campaign]'") from None
        self._ray = ray
        self.address = address
        if not ray.is_initialized():
            kwargs: dict[str, Any] = {"address": address} if address else {"num_cpus": num_cpus}
            root = str(Path(__file__).resolve().parent.parent.parent)
            ray.init(**kwargs, include_dashboard=False, log_to_driver=False, configure_logging=False,
                     runtime_env={"env_vars": {"PYTHONPATH": root, "PYTHONHASHSEED": "0"}})
        self.workers = int(ray.cluster_resources().get("CPU", 1))

    def run(self, mission: CampaignMission, specs: list[FlightSpec], folders: list[Path],
            personality: str = "ardupilot", target: Target | None = None) -> Iterator[dict[str, Any]]:
        ray = self._ray
        remote = ray.remote(num_cpus=1)(fly_one)
        where = {}
        for spec, folder in zip(specs, folders):
            # On this machine's own Ray the worker writes the folder itself; on a cluster the files come back.
            into = str(folder) if self.address is None else None
            where[remote.remote(mission, spec, into, personality, target)] = folder
        pending = list(where)
        while pending:
            done, pending = ray.wait(pending, num_returns=1)
            for ref in done:
                record = ray.get(ref)
                files = record.pop("files", None)
                if files is not None:
                    folder = where[ref]
                    folder.mkdir(parents=True, exist_ok=True)
                    for name, data in files.items():
                        (folder / name).write_bytes(data)
                    record["command"] = record["command"].replace(record["folder"], str(folder))
                    record["folder"] = str(folder)
                    (folder / RESULT).write_text(json.dumps(record, indent=1) + "\n")
                yield record

    def map(self, function: Callable[..., dict[str, Any]], jobs: Sequence[Job],
            kept: Sequence[str] | None = None) -> Iterator[tuple[Path, dict[str, Any]]]:
        """``function(*args, folder=FOLDER)`` for each job on a CPU of the cluster's; (folder, record) as each
        ends. On this machine's own Ray each writes its folder itself; on a cluster, into a folder of its own on
        its node, whose files (``kept``: those names; None: all) come back into FOLDER here."""
        ray = self._ray
        remote = ray.remote(num_cpus=1)(in_folder)
        where = {remote.remote(function, args, str(folder) if self.address is None else None, kept): folder
                 for args, folder in jobs}
        pending = list(where)
        while pending:
            done, pending = ray.wait(pending, num_returns=1)
            for ref in done:
                yield where[ref], landed(ray.get(ref), where[ref])

    def close(self) -> None:
        if self.address is None:
            self._ray.shutdown()
