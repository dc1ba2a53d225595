"""Drop-outs: when a vehicle has left the work, and its PoIs planned again over the vehicles still flying.

A vehicle has dropped out when an emergency takes charge of it (its API's ``emergency.in_charge``), when its run
ends with PoIs of its own not reached, or when its executive's API stays unreachable for ``lost_after_s``. Its PoIs
not yet reached, by its own count (the API's ``progress.reached``, read again at the drop-out), are allocated over
the vehicles still flying, from where each is now and with its charge now less what its own PoIs still need, and
sent with the API's add PoIs (``POST /api/v1/pois``), which holds them to the mission's limits and the battery
check of any change in flight. What the allocation or a vehicle refuses stays uncovered, with the reason.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from functools import partial
from typing import Any, Callable, Sequence

from executive.api.client import ApiError
from executive.fleet import runtime
from executive.fleet.allocation import VehicleStart
from executive.fleet.vehicles import VehicleTrack
from executive.mission.route.estimate import RouteParameters
from executive.mission.types import Poi
from executive.schema.clock import monotonic

MAX_ADDED = 50  # PoIs in one POST /api/v1/pois (executive.api.server)


def dropout_reason(v: VehicleTrack, alive: bool | None, now: float, lost_after_s: float) -> str | None:
    """Why ``v`` has dropped out now, or None while it flies its part."""
    emergency = v.emergency()
    if emergency:
        detail = ((v.state or {}).get("emergency") or {}).get("detail")
        return f"emergency {emergency} in charge" + (f": {detail}" if detail else "")
    if alive is False:
        return "its run ended"
    if v.last_ok and now - v.last_ok > lost_after_s:
        return f"its onboard API has not answered for {now - v.last_ok:.0f} s (lost_after_s {lost_after_s:g})"
    return None


def poi_json(p: Poi) -> dict[str, Any]:
    return {k: v for k, v in dict(lat=p.lat, lon=p.lon, alt=p.alt, hold_s=p.hold_s, photo=p.photo,
                                  name=p.name).items() if v is not None}


def start_of(v: VehicleTrack, route: RouteParameters, home: tuple[float, float], pois: Sequence[Poi]) -> VehicleStart:
    """Where ``v`` is now, with its charge now, and its own PoIs not yet reached kept (they count against its
    pack: the allocation adds to them, as the vehicle's own check of the change will)."""
    t = v.telemetry() or {}
    lat, lon = float(t.get("lat_deg") or home[0]), float(t.get("lon_deg") or home[1])
    charge = t.get("battery_remaining_pct")
    charge_now = float(charge) if charge is not None and charge >= 0 else 100.0
    if t.get("home_lat_deg") is not None:
        home = (float(t["home_lat_deg"]), float(t["home_lon_deg"]))
    return VehicleStart.planned(v.name, (lat, lon), home, route, charge_pct=charge_now, airborne=True,
                                keep=[pois[i] for i in v.left()])


@dataclass
class Sent:
    """What one survivor was asked to take and what it answered."""

    vehicle: str
    pois: list[int]
    accepted: bool = False
    reason: str = ""
    seconds: float = 0.0


@dataclass
class Reallocation:
    dropped: str
    reason: str
    left: list[int]
    routes: dict[str, list[int]] = field(default_factory=dict)
    sent: list[Sent] = field(default_factory=list)
    uncovered: list[tuple[int, str]] = field(default_factory=list)
    solve_s: float = 0.0
    accepted_s: float = 0.0  # from the drop-out to the last survivor's answer

    def as_json(self) -> dict[str, Any]:
        return {"dropped": self.dropped, "reason": self.reason, "left": self.left, "routes": self.routes,
                "sent": [vars(s) for s in self.sent], "uncovered": [list(u) for u in self.uncovered],
                "solve_s": round(self.solve_s, 3), "accepted_s": round(self.accepted_s, 3)}


def send_pois(v: VehicleTrack, indices: list[int], pois: Sequence[Poi]) -> Sent:
    """Add ``indices`` to ``v``'s mission through its API; on acceptance, the numbers its run gave them."""
    assert v.executive is not None
    api = v.executive.client(timeout_s=40.0)
    sent = Sent(v.name, list(indices))
    started = monotonic()
    for k in range(0, len(indices), MAX_ADDED):
        chunk = indices[k:k + MAX_ADDED]
        try:
            answer = api.add_pois([poi_json(pois[i]) for i in chunk], wait_s=30)
        except ApiError as exc:
            sent.reason = str(exc)
            break
        if not answer.accepted:
            sent.reason = answer.reason or answer.verdict
            break
        try:
            added = list((api.state().get("progress") or {}).get("added") or ())
        except ApiError:
            added = []
        new = sorted(n for n in added if n > len(v.numbers))
        if len(new) != len(chunk):  # its own numbering: after the file's and the earlier added ones
            new = list(range(len(v.numbers) + 1, len(v.numbers) + 1 + len(chunk)))
        for n, i in zip(new, chunk):
            while len(v.numbers) < n - 1:
                v.numbers.append(-1)
            v.numbers.append(i)
        v.assigned.extend(chunk)
    else:
        sent.accepted = True
    sent.seconds = monotonic() - started
    return sent


def reallocate(dropped: VehicleTrack, reason: str, event_time: float, survivors: Sequence[VehicleTrack],
               starts: Callable[[VehicleTrack], Any], pois: Sequence[Poi], allocate: Callable[..., Any],
               objective: str, time_limit_s: float) -> Reallocation:
    """Plan ``dropped``'s PoIs not yet reached over ``survivors`` (``starts(v)``: where each is now) and send
    them, each survivor in its own thread; ``event_time`` (monotonic()) is when the drop-out was seen.
    What a survivor refuses is planned again over the others, until none is left to ask."""
    left = dropped.left()
    out = Reallocation(dropped.name, reason, left)
    todo, candidates = list(left), list(survivors)
    refusals: dict[int, str] = {}
    while todo and candidates:
        solve = monotonic()
        allocation = allocate([starts(v) for v in candidates], [pois[i] for i in todo], objective=objective,
                              time_limit_s=time_limit_s)
        out.solve_s += monotonic() - solve
        routes = {name: [todo[j] for j in route] for name, route in allocation.routes.items() if route}
        for j, why in allocation.uncovered:
            refusals[todo[j]] = refusals.get(todo[j], why)
        for name, route in routes.items():
            out.routes.setdefault(name, []).extend(route)
        by_name = {v.name: v for v in candidates}
        results: dict[str, Sent] = {}

        def send(name: str, indices: list[int]) -> None:
            results[name] = send_pois(by_name[name], indices, pois)

        threads = [runtime.spawn(f"send to {name}", partial(send, name, indices)) for name, indices in routes.items()]
        for t in threads:
            t.join()
        out.sent += [results[name] for name in routes]
        again = []
        for sent in (results[name] for name in routes):
            if not sent.accepted:
                taken = set(by_name[sent.vehicle].assigned)
                for i in sent.pois:
                    if i not in taken:
                        refusals[i] = f"{sent.vehicle} refused it: {sent.reason}"
                        again.append(i)
                candidates.remove(by_name[sent.vehicle])
        todo = again
    out.accepted_s = monotonic() - event_time
    taken_now = {i for v in survivors for i in v.assigned}
    for i in left:
        if i not in taken_now:
            out.uncovered.append((i, refusals.get(i) or f"{dropped.name} dropped out ({reason}) and no vehicle "
                                                        f"is still flying its mission"))
    return out
