"""A first allocation for the makespan: one tour through every PoI, cut into one stretch per vehicle.

Route first, cluster second (Beasley 1983): PlanRoute's own planner lays one short tour through all the PoIs, and
it is cut into consecutive stretches of about equal flight, the longest as short as it can be (a bisection on
the longest flight, each stretch grown while it fits). OR-Tools' own first solutions leave vehicles idle under a
global span cost and its search takes tens of seconds to put them to work (bench/fleet.py); from these stretches
it starts balanced and improves them within the time limit.
"""

from __future__ import annotations

from collections.abc import Sequence
from itertools import pairwise
from typing import Any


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


def balanced(routes: list[list[int]], budgets: Sequence[float], arcs: Sequence[Any], allowed: Any,
             deadline: float) -> list[list[int]]:
    """``routes`` (one per vehicle, node indices in flight order) with PoIs moved off the longest one, each to its
    cheapest place in another route, while a move makes that pair's longer flight shorter and fits the other's
    budget (``allowed(node, vehicle)``: its limits let it fly it), until none does or ``deadline``
    (time.monotonic()). The stretches of one tour are cut for equal flight but each is then flown as a route of
    its own; this evens them out again before the solver's search, which a loaded machine may give little CPU."""
    import time

    import numpy as np
    routes = [list(r) for r in routes]
    times = [_whole(r, a) if r else 0.0 for r, a in zip(routes, arcs)]
    while time.monotonic() < deadline:
        v = max(range(len(routes)), key=lambda k: times[k])
        best: tuple[float, int, int, int, float, float] | None = None
        a = arcs[v]
        route = routes[v]
        for k, node in enumerate(route):
            before = route[k - 1] if k else None
            after = route[k + 1] if k + 1 < len(route) else None
            saved = _leg(a, before, node) + _leg(a, node, after) - _leg(a, before, after)
            if before is None and after is None:
                saved = times[v]
            left_v = times[v] - saved
            for w, other in enumerate(routes):
                if w == v or not allowed(node, w):
                    continue
                b = arcs[w]
                if other:
                    seq = np.array(other)
                    inner = b.between[seq[:-1], node] + b.between[node, seq[1:]] - b.between[seq[:-1], seq[1:]]
                    ends = [b.out[node] + b.between[node, seq[0]] - b.out[seq[0]],
                            b.between[seq[-1], node] + b.back[node] - b.back[seq[-1]]]
                    costs = np.concatenate([[ends[0]], inner, [ends[1]]])
                    p = int(costs.argmin())
                    added = float(costs[p])
                else:
                    p, added = 0, float(b.out[node] + b.back[node])
                new_w = times[w] + added
                worst = max(left_v, new_w)
                if new_w <= budgets[w] and worst < times[v] - 1e-6 and (best is None or worst < best[0]):
                    best = (worst, k, w, p, left_v, new_w)
        if best is None:
            break
        _, k, w, p, left_v, new_w = best
        routes[w].insert(p, routes[v].pop(k))
        times[v], times[w] = left_v, new_w
    return routes


def _leg(a: Any, x: int | None, y: int | None) -> float:
    """One arc of a route: from its start (x None) or to its end (y None)."""
    if x is None and y is None:
        return 0.0
    if x is None:
        return float(a.out[y])
    if y is None:
        return float(a.back[x])
    return float(a.between[x, y])
