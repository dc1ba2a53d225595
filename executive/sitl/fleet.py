"""Several real autopilots side by side, one per vehicle of a fleet: ArduCopter SITL instances (``-I 0/1/2``,
``SYSID_THISMAV`` 1/2/3) and PX4 SITL instances (each its own instance number), each on its own free ports, each
with its own home a few metres from its neighbours (as ``bt-exec fleet --sim N`` places its simulators)."""

from __future__ import annotations

from collections.abc import Sequence
from concurrent.futures import ThreadPoolExecutor
from pathlib import Path
from typing import Any

from executive.fleet.simulated import SPACING_M, simulated_homes
from executive.sitl.arducopter import SPEEDUP, ArduCopterSitl
from executive.sitl.px4 import Px4Sitl

KINDS = ("arducopter", "px4")
SitlVehicle = ArduCopterSitl | Px4Sitl


def start_fleet(workdir: Path, kinds: Sequence[str], home: tuple[float, float, float], speedup: float = SPEEDUP,
                spacing_m: float = SPACING_M, params: Sequence[dict[str, Any] | None] = (),
                arducopter_folder: Path | None = None, px4_folder: Path | None = None,
                homes: Sequence[tuple[float, float, float]] | None = None) -> list[SitlVehicle]:
    """One autopilot per entry of ``kinds`` ("arducopter" or "px4"), vehicle k (1..n) in ``workdir``/vehicle-k at
    the k-th of :func:`simulated_homes` (or of ``homes``, one each), with ``params[k-1]`` at start. Vehicle k is
    system k where it can be: a PX4's id is its instance number + 1, so it takes instance k-1 where that is
    free, and any ArduCopter is given an id no PX4 took. The PX4s start first (one at a time: each instance is
    chosen free), then the ArduCopters all at once. If any fails to start, those started are stopped and the
    error raised."""
    unknown = [k for k in kinds if k not in KINDS]
    if unknown:
        raise ValueError(f"SITL vehicles {unknown}: expected {' or '.join(KINDS)}")
    if homes is not None and len(homes) != len(kinds):
        raise ValueError(f"{len(homes)} homes for {len(kinds)} SITL vehicles: expected one each")
    homes = list(homes) if homes is not None else simulated_homes(len(kinds), home, spacing_m=spacing_m)
    started: dict[int, SitlVehicle] = {}

    def folder(k: int) -> Path:
        where = workdir / f"vehicle-{k}"
        where.mkdir(parents=True, exist_ok=True)
        return where

    def given(k: int) -> dict[str, Any] | None:
        return params[k - 1] if k <= len(params) else None

    try:
        for k, kind in enumerate(kinds, start=1):
            if kind == "px4":
                started[k] = Px4Sitl(folder(k), homes[k - 1], speedup, given(k), px4_folder, sysid=k,
                                     taken=[v.sysid for v in started.values()])
        used = {v.sysid for v in started.values()}
        copters = [(k, i) for i, k in enumerate(k for k, kind in enumerate(kinds, start=1) if kind == "arducopter")]
        ids: dict[int, int] = {}
        for k, _ in copters:
            ids[k] = k if k not in used else min(set(range(1, 256)) - used)
            used.add(ids[k])
        with ThreadPoolExecutor(max_workers=max(1, len(copters))) as pool:
            futures = {k: pool.submit(ArduCopterSitl, folder(k), homes[k - 1], speedup, given(k),
                                      arducopter_folder, instance, ids[k]) for k, instance in copters}
            failure: BaseException | None = None
            for k, future in futures.items():
                try:
                    started[k] = future.result()
                except BaseException as exc:  # the others still started: stop them below
                    failure = failure or exc
            if failure is not None:
                raise failure
    except BaseException:
        stop_fleet(list(started.values()))
        raise
    return [started[k] for k in range(1, len(kinds) + 1)]


def stop_fleet(vehicles: Sequence[SitlVehicle]) -> None:
    """Each stopped by its process id (SIGTERM, then SIGKILL after its grace), all at once."""
    for v in vehicles:
        if v.proc.poll() is None:
            v.proc.terminate()
    for v in vehicles:
        v.stop()

