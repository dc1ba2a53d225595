"""A survey band left by a vehicle that dropped out, handed to the vehicles still flying as survey work.

The band's points not yet reached (its grid, in the order its vehicle flies it: transect after transect) stay in
that order: they are cut only between two transects, into runs of whole transects, each run given to one
survivor, and sent with the API's add PoIs ``ordered`` (flown one after the other, after the survivor's own PoIs
left) with the survey's camera triggers: on at a run's first point (DO_SET_CAM_TRIGG_DIST at the survey's trigger
distance), off at its last, as the survey's grid switches them (executive.mission.survey).

Who takes what: the whole rest of the band goes to the survivor that lands soonest with it, by PlanRoute's
estimate and within its pack and limits (executive.fleet.allocation.VehicleStart); where none can take it whole,
transect after transect goes to the survivor that lands soonest with it, a survivor keeping consecutive
transects while they fit. A transect no survivor can take stays uncovered, with the nearest one's reason.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Sequence
from typing import Any

from executive.fleet.allocation import Allocation, VehicleStart
from executive.mission.survey import Survey
from executive.mission.types import Poi
from executive.schema.clock import monotonic


def transects(pois: Sequence[Poi]) -> list[list[int]]:
    """Indices into ``pois`` (a band's points left, in its order) grouped by transect, in order."""
    out: list[list[int]] = []
    last = None
    for i, poi in enumerate(pois):
        number = (poi.name or "").split()[1:2] or [str(i)]
        if out and number[0] == last:
            out[-1].append(i)
        else:
            out.append([i])
        last = number[0]
    return out


def band_allocation(starts: Sequence[VehicleStart], pois: Sequence[Poi], **_: Any) -> Allocation:
    """The band's points left (``pois``, in its order) over the survivors (``starts``: each where it is, its own
    PoIs left kept): as :func:`executive.fleet.allocation.allocate` answers, each route in the band's order."""
    began = monotonic()
    lines = transects(pois)
    given: dict[str, list[int]] = {s.name: [] for s in starts}
    uncovered: list[tuple[int, str]] = []

    def landing_s(s: VehicleStart, extra: Sequence[int]) -> float | None:
        """When ``s`` lands with ``extra`` after its own (None: not within its pack or limits)."""
        if any(s.refuses(pois[i], i + 1) for i in extra):
            return None
        seconds = s.flight_s([*s.keep, *(pois[i] for i in [*given[s.name], *extra])])
        if seconds > s.budget_s or s.refusal([pois[i] for i in [*given[s.name], *extra]], ordered=True):
            return None  # (its own check of the change, asked as it will be: VehicleStart.refusal)
        return seconds

    whole = [i for line in lines for i in line]
    fits = [(t, s) for s in starts for t in [landing_s(s, whole)] if t is not None]
    if fits:
        given[min(fits, key=lambda f: f[0])[1].name] = whole
    else:
        current: VehicleStart | None = None
        for line in lines:
            if current is not None and landing_s(current, line) is not None:
                given[current.name] += line
                continue
            fits = [(t, s) for s in starts for t in [landing_s(s, line)] if t is not None]
            if not fits:
                current = None
                uncovered += [(i, _refused(pois[i], i, starts)) for i in line]
                continue
            current = min(fits, key=lambda f: f[0])[1]
            given[current.name] += line
    estimates = {s.name: s.flight_s([*s.keep, *(pois[i] for i in given[s.name])]) for s in starts}
    return Allocation({k: tuple(v) for k, v in given.items()}, estimates, tuple(uncovered),
                      max(estimates.values(), default=0.0), None, monotonic() - began)


def _refused(poi: Poi, i: int, starts: Sequence[VehicleStart]) -> str:
    limits = [why for s in starts for why in [s.refuses(poi, i + 1)] if why]
    if len(limits) == len(starts) and limits:
        return f"{poi.label(i + 1)}: no vehicle still flying may fly it: {limits[0]}"
    return (f"{poi.label(i + 1)}: its transect fits no pack still flying (with the PoIs each has left, less its "
            f"reserve)")


def with_triggers(indices: Sequence[int], pois: Sequence[Poi], survey: Survey) -> list[Poi]:
    """The PoIs at ``indices`` (fleet numbers, in order) as one survivor flies them: the camera on at each run's
    first point and off at its last (a run: consecutive points of the fleet's grid), where the survey takes
    photos by distance; between, each point's own trigger (a survey without ``trigger_in_turnaround`` switches
    at every entry and exit). Each run's first point is reached on the survivor's layer (``in_run`` false), the
    rest along the run."""
    out = [dataclasses.replace(pois[i], in_run=k > 0 and indices[k - 1] == i - 1) for k, i in enumerate(indices)]
    if survey.photos != "distance" or not survey.trigger_m:
        return out
    for k, i in enumerate(indices):
        first = k == 0 or indices[k - 1] != i - 1
        last = k == len(indices) - 1 or indices[k + 1] != i + 1
        kind = (out[k].name or "").split()[-1:]
        if first and last:
            continue
        if first and out[k].trigger_m is None and (survey.trigger_in_turnaround or kind != ["turnaround"]):
            out[k] = dataclasses.replace(out[k], trigger_m=survey.trigger_m)
        elif last and not first:
            out[k] = dataclasses.replace(out[k], trigger_m=0.0)
    return out
