"""The quiet tick and stop (executive.tree.quiet_ticks) tick a tree exactly as py_trees' own do."""

from __future__ import annotations

from typing import Any

import py_trees
import pytest
from py_trees import behaviour, common, composites, decorators

from executive.tree import quiet_ticks

Status = common.Status


class Scripted(behaviour.Behaviour):
    """A leaf that returns the statuses it is given, one a tick, and notes every call py_trees makes of it."""

    def __init__(self, name: str, script: list[Any], trace: list[str]) -> None:
        super().__init__(name)
        self.script, self.trace, self.n = script, trace, 0

    def initialise(self) -> None:
        self.trace.append(f"{self.name}.initialise")

    def update(self) -> Any:
        status = self.script[self.n % len(self.script)]
        self.n += 1
        self.trace.append(f"{self.name}.update={status}")
        return status

    def terminate(self, new_status: Status) -> None:
        self.trace.append(f"{self.name}.terminate({new_status})")


def _tree(trace: list[str]) -> behaviour.Behaviour:
    """Emergencies before a remembered mission, as the shipped trees have them: guards, a oneshot, a parallel."""
    S, F, R = Status.SUCCESS, Status.FAILURE, Status.RUNNING

    def leaf(name: str, *script: Any) -> Scripted:
        return Scripted(name, list(script), trace)

    guard = composites.Sequence("guard", memory=False, children=[leaf("cond", F, F, S, F, F), leaf("act", R, S)])
    emergencies = composites.Selector("Emergencies", memory=False,
                                      children=[leaf("lost", F, F, F, R, F), guard, leaf("resync", F, R, F)])
    preflight = composites.Sequence("Preflight", memory=True,
                                    children=[leaf("standby", R, R, S), leaf("upload", R, F, S), leaf("arm", S)])
    flying = composites.Parallel("Flying", policy=common.ParallelPolicy.SuccessOnOne(),
                                 children=[leaf("monitor", R, R, R, S), leaf("change", R, "bogus", R)])
    mission = composites.Sequence("Mission", memory=True, children=[
        decorators.OneShot("Once", preflight, policy=common.OneShotPolicy.ON_SUCCESSFUL_COMPLETION), flying])
    return composites.Selector("Survey", memory=False, children=[emergencies, mission])


def _run(ticks: int) -> list[str]:
    trace: list[str] = []
    root = _tree(trace)
    for n in range(ticks):
        root.tick_once()
        trace.append(f"tick {n}: " + " ".join(f"{node.name}={node.status}" for node in root.iterate()))
    root.stop(Status.INVALID)
    trace.append("stopped: " + " ".join(f"{node.name}={node.status}" for node in root.iterate()))
    return trace


def test_this_py_trees_is_the_one_they_were_written_from() -> None:
    # A py_trees whose tick or stop has changed must be read again before the quiet ones stand in for it.
    assert quiet_ticks.installable() is None


def test_a_tree_ticks_the_same_with_the_quiet_tick_and_stop(monkeypatch: pytest.MonkeyPatch) -> None:
    own = _run(40)
    monkeypatch.setattr(behaviour.Behaviour, "tick", quiet_ticks._tick)
    monkeypatch.setattr(behaviour.Behaviour, "stop", quiet_ticks._stop)
    monkeypatch.setattr(common.Status, "__format__", quiet_ticks._format)
    quiet = _run(40)
    assert quiet == own
    assert any("terminate" in line for line in own) and any("=bogus" in line for line in own)


def test_an_invalid_status_is_still_an_error_and_invalid(monkeypatch: pytest.MonkeyPatch) -> None:
    errors: list[str] = []
    monkeypatch.setattr(behaviour.Behaviour, "tick", quiet_ticks._tick)
    leaf = Scripted("odd", ["bogus"], [])
    monkeypatch.setattr(leaf.logger, "error", errors.append)
    leaf.tick_once()
    assert leaf.status == Status.INVALID
    assert errors == ["A behaviour returned an invalid status, setting to INVALID [bogus][odd]"]


def test_a_status_formats_as_an_enum_does(monkeypatch: pytest.MonkeyPatch) -> None:
    own = [(f"{s}", format(s, ">20"), f"{s:<12}") for s in Status]
    monkeypatch.setattr(common.Status, "__format__", quiet_ticks._format)
    assert [(f"{s}", format(s, ">20"), f"{s:<12}") for s in Status] == own


def test_not_installed_while_py_trees_logs_at_debug(monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setattr(py_trees.logging, "level", py_trees.logging.Level.DEBUG)
    assert quiet_ticks.installable() == "py_trees logs at DEBUG"


def test_not_installed_over_another_tick(monkeypatch: pytest.MonkeyPatch) -> None:
    def tick(self: behaviour.Behaviour) -> Any:
        yield self
    monkeypatch.setattr(behaviour.Behaviour, "tick", tick)
    assert "Behaviour.tick is not the one" in str(quiet_ticks.installable())


def test_both_campaigns_workers_install_them(monkeypatch: pytest.MonkeyPatch, tmp_path) -> None:
    # A flight campaign's (engines.fly_one) and a fleet campaign's (fleet_campaign.fly_mission): each worker
    # process installs them before its first flight; the flights themselves are stubbed here.
    from executive.campaign import engines, fleet_campaign
    installed: list[str] = []
    monkeypatch.setattr(quiet_ticks, "install", lambda: installed.append("installed") or True)
    monkeypatch.setattr(engines, "fly", lambda *a, **k: {})
    monkeypatch.setattr(fleet_campaign, "fly", lambda *a, **k: {})
    engines.fly_one(None, None, str(tmp_path))
    fleet_campaign.fly_mission(None, None, str(tmp_path))
    assert installed == ["installed", "installed"]
