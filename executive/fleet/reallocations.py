"""Drop-outs planned together: several vehicles' PoIs not reached re-allocated in one solve (the coordinator's
re-plan queue, executive.fleet.coordinator), each vehicle's part then told as a re-allocation of its own, with
its own PoIs and its own time from its drop-out, as the coordinator's log and the campaign's rules read them."""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import replace
from typing import Any

from executive.fleet.dropouts import Reallocation
from executive.fleet.vehicles import VehicleTrack

Dropped = tuple[VehicleTrack, str, float]  # its track, why it dropped out, when (monotonic())


def together(batch: Sequence[Dropped]) -> Dropped:
    """One view of every vehicle in ``batch``: their PoIs not reached in their order, their reasons, the first
    drop-out's time; the vehicle itself for a batch of one."""
    if len(batch) == 1:
        return batch[0]
    view = VehicleTrack(" and ".join(t.name for t, _, _ in batch), -1, None,
                        assigned=[i for t, _, _ in batch for i in t.left()])
    return view, "; ".join(f"{t.name}: {why}" for t, why, _ in batch), min(event for _, _, event in batch)


def shares(r: Reallocation, batch: Sequence[Dropped]) -> list[Reallocation]:
    """``r`` (planned for ``batch`` together) as one re-allocation for each vehicle of it."""
    if len(batch) == 1:
        return [r]
    first = min(event for _, _, event in batch)
    return [_share(r, t, why, event - first) for t, why, event in batch]


def _share(r: Reallocation, dropped: VehicleTrack, reason: str, later_s: float) -> Reallocation:
    mine = set(dropped.left())
    return Reallocation(dropped.name, reason, [i for i in r.left if i in mine],
                        {n: [i for i in route if i in mine] for n, route in r.routes.items() if mine & set(route)},
                        [replace(s, pois=[i for i in s.pois if i in mine]) for s in r.sent if mine & set(s.pois)],
                        [u for u in r.uncovered if u[0] in mine], r.solve_s, r.accepted_s - later_s, r.waited_s,
                        kept={n: [i for i in k if i in mine] for n, k in r.kept.items() if mine & set(k)})


def write(log: Any, r: Reallocation, uncovered: dict[int, str]) -> None:
    """``r`` into the coordinator's log (executive.fleet.fleet_log.FleetLog), its uncovered PoIs into
    ``uncovered``."""
    for i, why in r.uncovered:
        uncovered[i] = why
        log.write("uncovered", f"PoI {i + 1}: {why}", poi=i + 1)
    taken: dict[str, int] = {}
    for sent in r.sent:
        if sent.accepted:
            taken[sent.vehicle] = taken.get(sent.vehicle, 0) + len(sent.pois)
    again = {sent.vehicle: sent.again for sent in r.sent if sent.again}
    log.write("reallocation", f"{r.dropped}'s {len(r.left)} PoIs: "
              + (", ".join(f"{n} took {k}" for n, k in taken.items()) or "none taken")
              + "".join(f"; {n} asked again {k} times" for n, k in again.items())
              + "".join(f"; {n} holds {len(k)} of them already (flown or ahead)" for n, k in r.kept.items())
              + f"; accepted {r.accepted_s:.2f} s after the drop-out"
              + (f" ({r.waited_s:.0f} s of it waiting to ask again)" if r.waited_s else ""), **r.as_json())
