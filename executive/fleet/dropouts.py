"""Drop-outs: when a vehicle has left the work, and its PoIs planned again over the vehicles still flying.

A vehicle has dropped out when an emergency takes charge of it (its API's ``emergency.in_charge``), when its run
ends with PoIs of its own not reached, or when its executive's API stays unreachable for ``lost_after_s``. Its PoIs
not yet reached, by its own count (the API's ``progress.reached``, read again at the drop-out), are allocated over
the vehicles still flying, from where each is now and with its charge now less what its own PoIs still need, and
sent with the API's add PoIs (``POST /api/v1/pois``), which holds them to the mission's limits and the battery
check of any change in flight. What the allocation or a vehicle refuses stays uncovered, with the reason.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from functools import partial
from typing import Any

from executive.api.client import ApiError
from executive.fleet import runtime
from executive.fleet.allocation import VehicleStart
from executive.fleet.band_handover import band_allocation, with_triggers
from executive.fleet.vehicles import VehicleTrack
from executive.mission.limits import Limits
from executive.mission.route.estimate import RouteParameters
from executive.mission.survey import Survey
from executive.mission.types import Poi
from executive.schema.clock import monotonic

MAX_ADDED = 50  # PoIs in one POST /api/v1/pois (executive.api.server)
# A survivor that refused for the moment (its mission not taking changes just then: resynchronising after a link
# outage of its own, its tree busy) is asked again, this many times at most, this long apart, once no other took
# those PoIs; a refusal of the PoIs themselves (its pack, its fence) is final.
ASK_AGAIN = 3
ASK_AGAIN_AFTER_S = 2.0
# ... but one still on the ground (its executive waiting for its autopilot's position: ArduCopter's EKF and GPS
# take 30-60 s from boot, the simulator's 40 s) is asked again up to this many times:
# given up on after three asks, a drop-out's whole share went uncovered while both survivors flew for minutes
# (fleet campaign seed 7, mission 163: charlie's executive killed 29 s in).
GROUND_ASKS = 60  # ASK_AGAIN_AFTER_S apart: two minutes
# A survivor whose API has not answered its polls (4 a second) for this long is not sent PoIs now: it refuses for
# the moment, and the others are asked. Sent to, a silent API holds the send for the client's 40 s and the re-plan
# queue behind it (fleet campaign seed 7, mission 334: bravo's PoIs sent to charlie 10 s into its silence).
QUIET_S = 5.0
# How the executive says its mission does not take a change just now (executive.tree.requests RequestDesk, the
# ChangeMission leaf): not what it thinks of the PoIs.
FOR_THE_MOMENT = ("is not being flown now", "requests are waiting for the tree", "was interrupted",
                  "not in control", "is in charge")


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
                                  name=p.name, trigger_m=p.trigger_m, in_run=p.in_run or None).items()
            if v is not None}


def start_of(v: VehicleTrack, route: RouteParameters, home: tuple[float, float], pois: Sequence[Poi],
             limits: Limits | None = None) -> VehicleStart:
    """Where ``v`` is now, with its charge now, and its own PoIs not yet reached kept (they count against its
    pack: the allocation adds to them, as the vehicle's own check of the change will); ``limits``: its
    mission's (FleetVehicle.limits()), held from its home as its API's add PoIs holds them."""
    t = v.telemetry() or {}
    lat, lon = float(t.get("lat_deg") or home[0]), float(t.get("lon_deg") or home[1])
    charge = t.get("battery_remaining_pct")
    charge_now = float(charge) if charge is not None and charge >= 0 else 100.0
    if t.get("home_lat_deg") is not None:
        home = (float(t["home_lat_deg"]), float(t["home_lon_deg"]))
    return VehicleStart.planned(v.name, (lat, lon), home, route, charge_pct=charge_now, airborne=True,
                                keep=[pois[i] for i in v.left()], limits=limits)


@dataclass
class Sent:
    """What one survivor was asked to take and what it answered."""

    vehicle: str
    pois: list[int]
    accepted: bool = False
    reason: str = ""
    seconds: float = 0.0
    again: int = 0  # 0: first asked; n: asked again the n-th time, after refusing for the moment
    unreachable: bool = False  # its API did not answer

    def for_the_moment(self) -> bool:
        """Refused because its mission took no change just then, not because of the PoIs."""
        return not self.accepted and (self.unreachable or any(p in self.reason for p in FOR_THE_MOMENT))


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
    waited_s: float = 0.0  # of that, the waits before asking again those that refused for the moment
    # A silent drop-out's PoIs, presumed flown on by it too (executive.fleet.silent): each with the seconds after
    # the drop-out it is predicted to pass it, and who took it.
    possibly_twice: list[dict[str, Any]] = field(default_factory=list)
    # Of ``left``, those a survivor holds already, flown or ahead (a silent vehicle heard again flies its own on,
    # and the one that took them could not skip them): not planned again. Survivor -> its PoIs.
    kept: dict[str, list[int]] = field(default_factory=dict)

    def as_json(self) -> dict[str, Any]:
        return {"dropped": self.dropped, "reason": self.reason, "left": self.left, "routes": self.routes,
                "sent": [vars(s) for s in self.sent], "uncovered": [list(u) for u in self.uncovered],
                "solve_s": round(self.solve_s, 3), "accepted_s": round(self.accepted_s, 3),
                "waited_s": round(self.waited_s, 3),
                "possibly_twice": self.possibly_twice, "kept": self.kept}


def send_pois(v: VehicleTrack, indices: list[int], pois: Sequence[Poi], survey: Survey | None = None) -> Sent:
    """Add ``indices`` to ``v``'s mission through its API; on acceptance, the numbers its run gave them.
    ``survey``: they are its transects, sent in their order with its camera triggers (executive.fleet.band_handover)."""
    assert v.executive is not None
    sent = Sent(v.name, list(indices))
    quiet = monotonic() - v.last_ok
    if v.last_ok and quiet > QUIET_S:
        sent.reason, sent.unreachable = f"its onboard API has not answered for {quiet:.0f} s", True
        return sent
    flown = dict(zip(indices, with_triggers(indices, pois, survey))) if survey is not None else {}
    api = v.executive.client(timeout_s=40.0)
    started = monotonic()
    for k in range(0, len(indices), MAX_ADDED):
        chunk = indices[k:k + MAX_ADDED]
        try:
            answer = api.add_pois([poi_json(flown.get(i) or pois[i]) for i in chunk], wait_s=30,
                                  ordered=survey is not None)
        except ApiError as exc:
            sent.reason, sent.unreachable = str(exc), True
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
               objective: str, time_limit_s: float, survey: Survey | None = None,
               able: Callable[[VehicleTrack], bool] | None = None,
               sleep: Callable[[float], None] = runtime.sleep,
               on_ground: Callable[[VehicleTrack], bool] | None = None) -> Reallocation:
    """Plan ``dropped``'s PoIs not yet reached over ``survivors`` (``starts(v)``: where each is now) and send
    them, each survivor in its own thread; ``event_time`` (monotonic()) is when the drop-out was seen.
    What a survivor refuses is planned again over the others, until none is left to ask; then those that
    refused only for the moment and are ``able`` again (flying their mission, PoIs of their own ahead) are asked
    again, ASK_AGAIN times at most (GROUND_ASKS those still ``on_ground``), ASK_AGAIN_AFTER_S apart (``sleep``:
    the fleet's clock). ``survey``: the
    PoIs are its band's points, handed over as survey work (executive.fleet.band_handover)."""
    if survey is not None:
        allocate = band_allocation
    left = dropped.left()
    out = Reallocation(dropped.name, reason, left)
    held = {i: v.name for v in survivors for i in v.assigned}  # reached by it already, or still ahead of it
    for i in left:
        if i in held:
            out.kept.setdefault(held[i], []).append(i)
    todo, candidates = [i for i in left if i not in held], list(survivors)
    refusals: dict[int, str] = {}
    waiting: dict[str, VehicleTrack] = {}  # refused for the moment: to be asked again
    asked_again: dict[str, int] = {}
    while todo:
        if not candidates:
            due = [v for v in waiting.values() if asked_again.get(v.name, 0) < (
                GROUND_ASKS if on_ground is not None and on_ground(v) else ASK_AGAIN)]
            if not due:
                break
            waited = monotonic()
            sleep(ASK_AGAIN_AFTER_S)
            out.waited_s += monotonic() - waited
            for v in due:
                asked_again[v.name] = asked_again.get(v.name, 0) + 1
            candidates = [v for v in due if able is None or able(v)]
            waiting = {n: v for n, v in waiting.items() if v not in candidates}
            if not candidates:
                continue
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

        def send(name: str, indices: list[int]) -> None:  # joined in the round that made it
            try:
                results[name] = send_pois(by_name[name], indices, pois, survey)  # noqa: B023
            except Exception as exc:  # its API's answer not understood, its socket reset: asked again
                results[name] = Sent(name, list(indices), reason=f"{exc!r}", unreachable=True)  # noqa: B023

        threads = [runtime.spawn(f"send to {name}", partial(send, name, indices)) for name, indices in routes.items()]
        for t in threads:
            t.join()
        for name in routes:
            results[name].again = asked_again.get(name, 0)
        out.sent += [results[name] for name in routes]
        again = []
        for sent in (results[name] for name in routes):
            if sent.for_the_moment():
                waiting[sent.vehicle] = by_name[sent.vehicle]
            if not sent.accepted:
                taken = set(by_name[sent.vehicle].assigned)
                for i in sent.pois:
                    if i not in taken:
                        refusals[i] = f"{sent.vehicle} refused it: {sent.reason}" + (
                            f" (asked again {sent.again} times)" if sent.again else "")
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
