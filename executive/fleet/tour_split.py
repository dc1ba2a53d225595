"""A first allocation for the makespan: one tour through every PoI, cut into one stretch per vehicle.

Route first, cluster second (Beasley 1983): PlanRoute's own planner lays one short tour through all the PoIs, and
it is cut into consecutive stretches of about equal flight, the longest as short as it can be (a bisection on
the longest flight, each stretch grown while it fits). OR-Tools' own first solutions leave vehicles idle under a
global span cost and its search takes tens of seconds to put them to work (bench/fleet.py); from these stretches
it starts balanced and improves them within the time limit.
"""

from __future__ import annotations

from itertools import pairwise
from typing import Any, Sequence


def nearest_order(d: Any) -> list[int]:
    """The nearest-neighbour tour from node 0 over a distance matrix, as PoI indices (node k is PoI k - 1)."""
    import numpy as np
    n = d.shape[0]
    left = np.ones(n, dtype=bool)
    left[0] = False
    here, order = 0, []
    for _ in range(n - 1):
        row = np.where(left, d[here], np.inf)
        here = int(row.argmin())
        left[here] = False
        order.append(here - 1)
    return order


def stretches(order: Sequence[int], budgets: Sequence[float], arcs: Sequence[Any]) -> list[list[int]]:
    """``order`` (node indices along one tour) cut into one stretch per vehicle, stretch k flown by vehicle k,
    each within its budget, the longest flight as short as the bisection finds it. Where the budgets cannot
    take the whole tour, what is left at its end is in no stretch (the solver may still place it)."""
    n_v = len(budgets)

    def cut(limit: float) -> tuple[list[list[int]], bool]:
        out: list[list[int]] = []
        at = 0
        for v in range(n_v):
            cap, a = min(limit, budgets[v]), arcs[v]
            stretch: list[int] = []
            inner = 0.0
            while at < len(order):
                node = order[at]
                grown = inner + float(a.between[stretch[-1], node]) if stretch else 0.0
                start = float(a.out[stretch[0] if stretch else node])
                if start + grown + float(a.back[node]) > cap:
                    break
                stretch.append(node)
                inner = grown
                at += 1
            out.append(stretch)
        return out, at == len(order)

    if not order:
        return [[] for _ in range(n_v)]
    low, high = 0.0, _whole(order, arcs[0])
    best, whole = cut(high)
    if not whole:
        return cut(float("inf"))[0]
    for _ in range(40):
        middle = (low + high) / 2
        got, whole = cut(middle)
        if whole:
            best, high = got, middle
        else:
            low = middle
        if high - low < 0.5:
            break
    return best


def _whole(order: Sequence[int], a: Any) -> float:
    """One vehicle flying the whole tour: the bisection's upper end."""
    inner = sum(float(a.between[x, y]) for x, y in pairwise(order))
    return float(a.out[order[0]]) + inner + float(a.back[order[-1]])
