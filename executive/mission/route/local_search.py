"""Improving a tour: 2-opt and Or-opt over neighbour lists, with double-bridge kicks between."""

from __future__ import annotations

import math
import random
from collections.abc import Sequence
from typing import Any

GLOBAL_KICKS = 0.25  # the share of kicks cut anywhere in the tour rather than nearby


EPS = 1e-7


def neighbour_lists(m: Any, k: int, points: Sequence[tuple[float, float]] | None, n: int) -> list[list[int]]:
    """Each node's ``k`` nearest, and with ``points`` (lat, lon of nodes 0..n-1) the nearest two in each
    quadrant around it, so that a route can leave a dense cluster for the next one."""
    import numpy as np
    size = m.shape[0]
    ranked = np.argsort(m + np.diag(np.full(size, math.inf)), axis=1)
    near = [list(row[:k]) for row in ranked.tolist()]
    if points is None:
        return near
    lat = np.array([p[0] for p in points])
    lon = np.array([p[1] for p in points])
    for i in range(n):
        quadrant = (lat >= lat[i]).astype(int) * 2 + (lon >= lon[i]).astype(int)
        order = ranked[i]
        order = order[order < n]
        for q in range(4):
            picks = [int(j) for j in order[quadrant[order] == q][:2] if j != i]
            near[i] += [j for j in picks if j not in near[i]]
    for i in range(n, size):  # the open route's dummy node
        near[i] = list(ranked[i][:k])
    return [sorted(row, key=lambda j: float(m[i][j])) for i, row in enumerate(near)]


class LocalSearch:
    """2-opt and Or-opt (segments of 1..3) over neighbour lists, with don't-look bits, on a closed tour."""

    def __init__(self, dist: Any, near: list[list[int]], tour: list[int]) -> None:
        self.dist, self.near = dist, near  # dist[a][b]: a list of rows, or rows that compute (route.distances)
        self.delta = 0.0  # the change in length since it was last reset
        self.tour: list[int] = []
        self.pos: list[int] = []
        self.restore(tour)

    def restore(self, tour: list[int], pos: list[int] | None = None) -> None:
        """Start again from ``tour`` (and its positions, when the caller kept them)."""
        self.tour = list(tour)
        if pos is not None:
            self.pos = list(pos)
        else:
            self.pos = [0] * len(tour)
            for i, c in enumerate(tour):
                self.pos[c] = i

    def cost(self) -> float:
        t, d = self.tour, self.dist
        return float(sum(d[t[i - 1]][t[i]] for i in range(len(t))))

    def run(self, active: set[int]) -> None:
        queue = list(active)
        queued = set(active)
        while queue:
            a = queue.pop()
            queued.discard(a)
            changed = self._two_opt(a) or self._or_opt(a)
            if changed:
                for c in changed:
                    if c not in queued:
                        queued.add(c)
                        queue.append(c)

    def _two_opt(self, a: int) -> tuple[int, ...] | None:
        t, pos, d = self.tour, self.pos, self.dist
        n = len(t)
        for forward in (True, False):
            pa = pos[a]
            b = t[(pa + 1) % n] if forward else t[pa - 1]
            dab = d[a][b]
            for c in self.near[a]:
                dac = d[a][c]
                if dac >= dab:
                    break
                pc = pos[c]
                e = t[(pc + 1) % n] if forward else t[pc - 1]
                if c == b or e == a:
                    continue
                delta = dac + d[b][e] - dab - d[c][e]
                if delta < -EPS:
                    self.delta += delta
                    if forward:
                        self._reverse(pos[b], pc)  # a b ... c e  ->  a c ... b e
                    else:
                        self._reverse(pc, pos[b])  # e c ... b a  ->  e b ... c a
                    return (a, b, c, e)
        return None

    def _reverse(self, i: int, j: int) -> None:
        """Reverse the tour from position i to j (inclusive, going forward, wrapping), or its complement."""
        t, pos = self.tour, self.pos
        n = len(t)
        length = (j - i) % n + 1
        if 2 * length > n:
            i, j = (j + 1) % n, (i - 1) % n
            length = n - length
        for _ in range(length // 2):
            ci, cj = t[i], t[j]
            t[i], t[j] = cj, ci
            pos[cj], pos[ci] = i, j
            i = (i + 1) % n
            j = (j - 1) % n

    def _or_opt(self, a: int) -> tuple[int, ...] | None:
        t, pos, d = self.tour, self.pos, self.dist
        n = len(t)
        if n < 8:
            return None
        for seg_len in (1, 2, 3):
            pa = pos[a]
            seg = [t[(pa + s) % n] for s in range(seg_len)]
            e = seg[-1]
            p, q = t[pa - 1], t[(pa + seg_len) % n]
            removed = d[p][a] + d[e][q] - d[p][q]
            if removed <= EPS:
                continue
            inside = set(seg)
            for end, other in ((a, e), (e, a)):
                for c in self.near[end]:
                    if d[end][c] >= removed:
                        break
                    if c in inside:
                        continue
                    for cn in (t[(pos[c] + 1) % n], t[pos[c] - 1]):
                        if cn in inside or {c, cn} == {p, q}:
                            continue
                        # insert between c and cn with ``end`` next to c
                        added = d[c][end] + d[other][cn] - d[c][cn]
                        if added < removed - EPS:
                            self.delta += added - removed
                            self._move(seg, c, cn, end)
                            return (p, q, c, cn, a, e)
        return None

    def _move(self, seg: list[int], c: int, cn: int, end: int) -> None:
        """Take ``seg`` out and put it between neighbours c and cn, ``end`` of it beside c: two slice
        operations, and the positions of what lies between the two places renumbered."""
        t, pos = self.tour, self.pos
        n, length = len(t), len(seg)
        if pos[seg[0]] + length > n:  # the segment wraps round the list's end: turn the list first (rare)
            self._rotate(pos[seg[0]])
        i = pos[seg[0]]
        del t[i:i + length]
        j = pos[c] - length if pos[c] > i else pos[c]
        piece = seg if seg[0] == end else seg[::-1]
        if t[(j + 1) % (n - length)] == cn:  # c then cn going forward: c end ... other cn
            at = j + 1
            t[at:at] = piece
        else:  # cn then c going forward: cn other ... end c
            at = j
            t[at:at] = piece[::-1]
        for k in range(min(i, at), max(i, at) + length):
            pos[t[k]] = k

    def _rotate(self, start: int) -> None:
        self.tour[:] = self.tour[start:] + self.tour[:start]
        for k, x in enumerate(self.tour):
            self.pos[x] = k

    def double_bridge(self, rng: random.Random, window: int) -> set[int]:
        """A B C D -> A C B D over three cuts within ``window`` positions (one kick in GLOBAL_KICKS over the
        whole tour); returns the nodes at the cuts."""
        t, pos = self.tour, self.pos
        n = len(t)
        if n < 8:
            return set(t)
        window = n - 1 if rng.random() < GLOBAL_KICKS else min(n - 1, window)
        start = rng.randrange(n)
        cuts = sorted(rng.sample(range(1, window), 3))
        if start + window >= n:  # the window wraps round the list's end: turn the list first
            self._rotate(start)
            start = 0
        i, j, k = (start + c for c in cuts)
        d = self.dist
        after = t[k % n]
        self.delta += (d[t[i - 1]][t[j]] + d[t[k - 1]][t[i]] + d[t[j - 1]][after]
                       - d[t[i - 1]][t[i]] - d[t[j - 1]][t[j]] - d[t[k - 1]][after])
        t[i:k] = t[j:k] + t[i:j]
        for x in range(i, k):
            pos[t[x]] = x
        m = i + (k - j)  # where B starts now
        return {t[x % n] for c in (i, m, k) for x in (c - 1, c)}
