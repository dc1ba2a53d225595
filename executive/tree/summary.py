"""The summary builder: how a run ended (executive.tree.run_result.RunResult), from the tree's end, the emergencies
that fired, and the leaves' outputs read by role (executive.tree.outputs)."""

from __future__ import annotations

from collections.abc import Iterable
from typing import Any

import py_trees

from executive.mavlink.snapshot import Snapshot
from executive.schema.ports import Output
from executive.tree import blackboard
from executive.tree.blackboard import Emergency, MissionContext
from executive.tree.outcome import Outcome
from executive.tree.outputs import Outputs
from executive.tree.requests import ChangeRequest
from executive.tree.run_result import LinkTally, RunResult, landed_at, pois_accounted


def tick_cost(seconds: Iterable[float]) -> dict[str, float] | None:
    """How long a tick took (each its own duration, in seconds): median, 99th percentile and max, in ms."""
    ms = sorted(t * 1000 for t in seconds)
    if not ms:
        return None
    return {"median": round(ms[len(ms) // 2], 3), "p99": round(ms[min(len(ms) - 1, int(len(ms) * 0.99))], 3),
            "max": round(ms[-1], 3)}


def progress_held_late(plan: Any, progress: Any, changes: Any, reached: tuple[int, ...], fired: Iterable[str]) -> Any:
    """MonitorMission's ``progress`` held to the MISSION_ITEM_REACHED heard since (``reached``, the snapshot's),
    as the summary counts it: an emergency halts MonitorMission at the tick it fires, and the vehicle may have
    reached a PoI just before it (or reach it while the failsafe's mode is being taken). ``progress`` itself where
    nothing is to be added, and after the mission changed or was replaced (its items reached are another plan's)."""
    from executive.mission.progress import Progress
    if plan is None or not isinstance(progress, Progress) or (changes is not None and changes.history) \
            or Emergency.MISSION_REPLACED.value in fired:
        return progress
    return plan.confirmed_late(progress, reached)


class SummaryBuilder:
    """The result of ``root``'s run of ``mission``, read from what its leaves wrote (``outputs``)."""

    def __init__(self, root: py_trees.behaviour.Behaviour, mission: MissionContext, outputs: Outputs) -> None:
        self.root = root
        self._mission = mission
        self._outputs = outputs
        self._flight_home: tuple[float, float] | None = None

    def saw(self, snapshot: Snapshot) -> None:
        """Each tick's telemetry: home as it was in the air. PX4, disarmed and landed, moves home to where it
        stands (after an RTL to a rally point, HOME_POSITION is the rally point, maybe before a HEARTBEAT says
        disarmed), so where it landed is measured from the flight's home."""
        if snapshot.armed and not snapshot.on_ground and snapshot.home is not None:
            self._flight_home = snapshot.home

    def result(self, snapshot: Snapshot, duration: float, ticks: int, tick_seconds: Iterable[float],
               stop_reason: str | None, aborted: ChangeRequest | None, tally: LinkTally | None = None) -> RunResult:
        """``snapshot`` the last telemetry; ``stop_reason`` a stop asked for, ``aborted`` the onboard API's
        request that aborted the flight; ``tally`` the link's own counts, taken when it closed."""
        out = self._outputs.get
        fired = list(blackboard.read("emergency") or ())
        detail = blackboard.read("emergency_detail") or {}
        plan = out(Output.MISSION_PLAN)
        # MonitorMission's progress, not the last snapshot's: after landing
        # ArduPilot's MISSION_CURRENT goes back, and ITEM_REACHED lost in an outage never come.
        progress = out(Output.PROGRESS)
        if plan is not None and progress is None:
            progress = plan.progress(snapshot.mission_reached, None)
        route = out(Output.ROUTE)
        changes = out(Output.MISSION_CHANGES)
        progress = progress_held_late(plan, progress, changes, snapshot.mission_reached, fired)
        pois = out(Output.POIS)
        if pois is None and self._mission.document is not None:  # stopped before the PoIs were read
            pois = self._mission.document.pois
        total, reached, unconfirmed, done = pois_accounted(progress, route, changes, self._mission, pois)
        upload = out(Output.UPLOAD)
        common: dict[str, Any] = dict(pois_total=total, pois_reached=reached, pois_unconfirmed=unconfirmed,
                      pois_done=tuple(sorted(done)), resumed_from=self._mission.resumed_from, duration_s=duration,
                      ticks=ticks, route=self._route_summary(route),
                      upload_s=upload.seconds if upload else None, emergencies=fired,
                      upload_refusals=tuple(str(r) for r in upload.refusals) if upload else (),
                      link_outages=snapshot.link_outages, autopilot_reboots=snapshot.autopilot_reboots,
                      bad_frames=tally.bad_frames if tally is not None else snapshot.bad_frames,
                      signing=tally.signing if tally is not None else None, tick_ms=tick_cost(tick_seconds),
                      fence=self._fence_summary(),
                      landed_at=landed_at(snapshot, self._mission.geofence, self._flight_home),
                      changes=changes.summary() if changes is not None and (changes.history or changes.refused)
                      else None)
        Status = py_trees.common.Status
        if fired:
            # The branch in charge at the end: the one with the highest priority (tree order).
            branch = self._in_charge(fired)
            outcome = {Emergency.LINK_LOST.value: Outcome.NO_LINK,
                       Emergency.MISSION_REPLACED.value: Outcome.MISSION_REPLACED}.get(branch, Outcome.ABORTED)
            reason = f"{branch}: {detail.get(branch, '')}".strip()
            if stop_reason is not None:  # stopped while an emergency was in charge: both are said
                reason += f"; then {stop_reason}"
            return RunResult(outcome, reason, emergency=branch, **common)
        if stop_reason is not None:
            return RunResult(Outcome.ABORTED, stop_reason, **common)
        if aborted is not None:
            return RunResult(Outcome.ABORTED, f"aborted by request {aborted.id} ({aborted.action}) from "
                                              f"{aborted.source or '?'}", **common)
        if self.root.status == Status.SUCCESS:
            return RunResult(Outcome.COMPLETED, "mission completed", **common)
        tip = self.root.tip()
        reason = f"{tip.name}: {tip.feedback_message}" if tip is not None else "the tree failed"
        return RunResult(Outcome.ABORTED, reason, **common)

    def _route_summary(self, route: Any) -> dict[str, Any] | None:
        """The route's summary, its order numbered as the PoIs are in the file (a resumed flight flies some)."""
        if route is None:
            return None
        out: dict[str, Any] = route.summary()
        numbers = self._mission.poi_numbers
        if numbers is not None and all(i < len(numbers) for i in route.order):  # PoIs added before take-off:
            out["order"] = [numbers[i] for i in route.order]  # the changes' record numbers them (ChangeMission)
        return out

    def _fence_summary(self) -> dict[str, Any] | None:
        fence = self._mission.geofence
        uploaded, written = self._outputs.get(Output.FENCE_UPLOAD), self._outputs.get(Output.FENCE_PARAMETERS)
        if not fence.defined and not fence.rally and uploaded is None:
            return None
        return {"autopilot_fence": str(self._mission.autopilot_fence), **fence.summary(),
                "uploaded": uploaded, "parameters_written": written}

    def _in_charge(self, fired: list[str]) -> str:
        order = [str(b) for b in (getattr(n, "branch", None) for n in self.root.iterate()) if b]
        ranked = [b for b in fired if b in order]
        if not ranked:
            return fired[-1]
        return min(ranked, key=order.index)
