"""The fleet tests' fake executives: the API client the coordinator calls, with what it asked noted in order."""

from __future__ import annotations

from collections.abc import Sequence
from types import SimpleNamespace
from typing import Any

import pytest

PAUSE_LEASE_S = 10.0  # executive.fleet.leases: the coordinator's pauses end by themselves unless renewed


class FakeApi:
    """An executive's API client (executive.api.client.ApiClient) as the coordinator calls it: each pause (with
    its lease) and resume accepted and noted in ``asked`` (``"bravo"``, ``"resume bravo"``); PoIs added answered
    in turn from ``answers`` (``""`` accepted, else the refusal; accepted once they run out) and counted in
    ``state()``'s ``progress.added``."""

    def __init__(self, asked: list[str], name: str, answers: Sequence[str] = ()) -> None:
        self.asked, self.name = asked, name
        self.answers, self.added = list(answers), 0
        self.held_by: tuple[str, ...] = ()  # the holds its resume leaves (an operator's pause)

    def pause(self, wait_s: float = 5, for_s: float | None = None, holder: str | None = None) -> Any:
        assert for_s == PAUSE_LEASE_S and holder == "fleet"  # its own hold, ending by itself unless renewed
        self.asked.append(self.name)
        return SimpleNamespace(accepted=True, reason="", body={})

    def resume(self, wait_s: float = 5, holder: str | None = None, every: bool = False) -> Any:
        assert holder == "fleet" and not every  # its own hold only: an operator's pause stays
        self.asked.append(f"resume {self.name}")
        left = self.held_by
        return SimpleNamespace(accepted=True, reason="", body={"held_by": list(left)} if left else {})

    def add_pois(self, pois: list[dict[str, Any]], wait_s: float = 30, ordered: bool = False) -> Any:
        why = self.answers.pop(0) if self.answers else ""
        if not why:
            self.added += len(pois)
        return SimpleNamespace(accepted=not why, reason=why, verdict="refused" if why else "accepted")

    def state(self) -> dict[str, Any]:
        return {"progress": {"added": list(range(2, 2 + self.added))}}


class FakeExecutive:
    """A vehicle's executive, started by the coordinator, its API at ``api``."""

    started = True

    def __init__(self, api: FakeApi) -> None:
        self.api = api

    def client(self, timeout_s: float = 5.0) -> FakeApi:
        return self.api


class Executives:
    """Makes each vehicle's fake executive; ``asked`` is what the coordinator asked of them all, in order."""

    def __init__(self) -> None:
        self.asked: list[str] = []

    def __call__(self, name: str, answers: Sequence[str] = ()) -> Any:
        return FakeExecutive(FakeApi(self.asked, name, answers))


@pytest.fixture
def executives() -> Executives:
    return Executives()
