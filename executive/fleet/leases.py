"""Leases: every hold the coordinator places on a vehicle ends by itself unless the coordinator renews it.

No executive depends on the coordinator: a vehicle it holds and then leaves alone (it died, or lost the radio)
must not hover until its pack calls it home, nor stay on the ground for ever. So each of its holds is a lease:

- a pause (the separation watch, landings in turn) is asked with ``for_s`` (PAUSE_LEASE_S): the vehicle's
  ChangeMission resumes the mission by itself once it runs out. (An operator's pause, without one, holds until
  resumed.)
- the hold to take off in turn (executive.fleet.takeoffs): the fleet released, a vehicle waiting on the ground
  has its ``fleet_hold`` input (HOLD_INPUT) set to a number other than 0; its WaitForStart takes off by itself
  once that number has not changed for TAKEOFF_LEASE_S.

While a hold is needed the coordinator renews it every RENEW_S: a pause again (its API takes it as the hold mode
already, the lease from then), a new number. Its tick (0.2 s) and its polls of each vehicle (4 a second) are far
faster; a renewal is one API write (at most 5 s waiting for the tree's verdict), so with 10 s leases one renewal
stuck to its limit and the next one lost still hold. 10 s of hover is under 1 % of a 20-minute pack, at most
that much flight lost when the coordinator dies. A coordinator started again (``--attach``) takes over every hold
it finds (the watch's ``held``, those waiting to take off): renewed at its first tick, a few seconds after the
start, within the lease of the one that died; a hold that lapsed before is flown on, and the watch pauses again
any pair still close.
"""

from __future__ import annotations

import logging
from collections.abc import Collection, Sequence
from dataclasses import dataclass, field
from functools import partial
from typing import Any

from executive.api.client import ApiError
from executive.mission.pause_holds import FLEET
from executive.schema.clock import wall

log = logging.getLogger("bt_exec.fleet")

PAUSE_LEASE_S = 10.0
TAKEOFF_LEASE_S = 10.0
RENEW_S = 2.0
HOLD_INPUT = "fleet_hold"
PAUSE, TURN = "pause", "turn"


@dataclass
class Leases:
    """When each hold was last placed or renewed (the coordinator's clock), by (kind, vehicle)."""

    renew_s: float = RENEW_S
    renewed: dict[tuple[str, str], float] = field(default_factory=dict)
    inherited: set[tuple[str, str]] = field(default_factory=set)  # placed by a coordinator before (--attach)
    last_number: int = 0

    def number(self) -> int:
        """A take-off hold's next number: its clock's milliseconds, each one larger than the last (a coordinator
        started again does not give a number the one before gave)."""
        self.last_number = max(self.last_number + 1, int(wall() * 1000))
        return self.last_number

    def placed(self, kind: str, name: str, now: float) -> None:
        self.renewed[(kind, name)] = now

    def due(self, kind: str, holding: Sequence[str], now: float, busy: Collection[str] = ()) -> list[str]:
        """Of the vehicles ``holding`` (a hold of ``kind`` needed now), those to renew now: none placed yet,
        or RENEW_S since, and not ``busy`` (a request of the coordinator's to it under way); the holds of vehicles
        no longer holding are forgotten."""
        for key in [k for k in self.renewed if k[0] == kind and k[1] not in holding]:
            del self.renewed[key]
        out = [n for n in holding if n not in busy
               and now - self.renewed.get((kind, n), -self.renew_s) >= self.renew_s]
        for n in out:
            self.renewed[(kind, n)] = now  # tried again RENEW_S on, whatever the answer
        return out


def started(state: dict[str, Any] | None) -> bool:
    """Its tree has gone past WaitForStart (released, or its hold lapsed), as its last state shows it."""
    return any(n.get("class") == "WaitForStart" and n.get("status") == "SUCCESS"
               for n in (state or {}).get("tree") or ())


def pause(c: Any, t: Any) -> Any:
    """The fleet's pause of ``t`` (its lease, as the holder ``fleet``). An executive from before pause holders
    refuses the field (a 400 naming it): paused without it, its pause then the operator's (a resume by anyone
    ends it), and the coordinator's log says so once."""
    client = t.executive.client()
    try:
        return client.pause(wait_s=5, for_s=PAUSE_LEASE_S, holder=FLEET)
    except ApiError as exc:
        if exc.status != 400 or exc.body.get("field") != "holder":
            raise
    if t.name not in c.holderless:
        c.holderless.add(t.name)
        c.log.write("note", f"{t.name}: its executive takes no pause holder (an older bt-exec): paused without it, "
                            f"an operator's resume ends the fleet's hold too", vehicle=t.name)
    return client.pause(wait_s=5, for_s=PAUSE_LEASE_S)


def takes_hold(t: Any) -> bool:
    """The vehicle's tree takes the hold to take off in turn: ours (the gated tree declares it), or an api:
    vehicle whose own tree declares the input ``fleet_hold`` (without it, a coordinator that dies while it waits
    for its turn leaves it on the ground)."""
    e = t.executive
    if e is None:
        return False
    return e.started or isinstance(((t.state or {}).get("inputs") or {}).get(HOLD_INPUT), dict)


def renew(c: Any, now: float) -> None:
    """The coordinator's (executive.fleet.coordinator) renewals due this tick: each paused vehicle's pause, each
    hold to take off in turn; one that took off by itself (its hold lapsed) counted as released."""
    held = [n for n in c.watch.held if c._track(n).executive is not None]
    for name in c.leases.due(PAUSE, held, now, busy=set(c._pending)):
        c._pending.add(name)
        c._submit(partial(_renew_pause, c, name))
    waiting = list(c.takeoffs.waiting) if c.takeoffs is not None else []
    for name in waiting:
        t = c._track(name)
        if started(t.state):
            c.takeoffs.lapsed(name, now)
            c.log.write("takeoff", f"{name} took off by itself: its hold to take off in turn lapsed", vehicle=name,
                        lapsed=True)
    ours = [n for n in c.takeoffs.waiting if takes_hold(c._track(n))] if c.takeoffs is not None else []
    for name in c.leases.due(TURN, ours, now):
        c._submit(partial(_renew_turn, c, name))


def _took_over(c: Any, kind: str, name: str, what: str) -> None:
    if (kind, name) in c.leases.inherited:
        c.leases.inherited.discard((kind, name))
        c.log.write("lease", f"{name}: {what} taken over from the coordinator before, renewed", vehicle=name,
                    hold=kind)


def _renew_pause(c: Any, name: str) -> None:
    t = c._track(name)
    try:
        answer = pause(c, t)
        if answer.accepted:
            _took_over(c, PAUSE, name, f"its pause (giving way to {c.watch.held.get(name)})")
    except ApiError as exc:  # tried again RENEW_S on; its lease runs meanwhile
        log.info("pause of %s not renewed: %s", name, exc)
    finally:
        c._pending.discard(name)


def _renew_turn(c: Any, name: str) -> None:
    t = c._track(name)
    try:
        if t.executive.client().set_input(HOLD_INPUT, c.leases.number(), wait_s=5).accepted:
            _took_over(c, TURN, name, "its hold to take off in turn")
    except ApiError as exc:  # tried again RENEW_S on; its lease runs meanwhile
        log.info("hold of %s to take off in turn not renewed: %s", name, exc)
