"""Contracts that were strings are enums whose values are the strings the files, the API and the summary say: an
emergency branch, how a flight ends (a mission's ``end``, an abort's ``action``, ``on_stop``), a transfer's kind."""

from __future__ import annotations

import json

from behaviours import BatteryLow, BuildMission, EndMission, PlanRoute
from executive.mavlink.mission_transfer import TransferKind
from executive.mission.types import END_ACTIONS, EndAction
from executive.sdk import Board, flying
from executive.tree.blackboard import KEYS, Emergency
from executive.tree.outcome import StopAction
from executive.vehicle.interface import MISSION


def test_a_fired_branch_is_an_emergency_member_and_says_its_name():
    board = Board()
    board.set(flying(battery_remaining_pct=10))
    board.tick(BatteryLow(remaining_pct=25))
    fired = board.get("emergency")
    assert fired == ("battery_low",) and fired[0] is Emergency.BATTERY_LOW
    assert json.dumps({"emergency": fired[0], "fired": list(fired)}) == \
        '{"emergency": "battery_low", "fired": ["battery_low"]}'
    assert f"EMERGENCY {fired[0]}" == "EMERGENCY battery_low" and KEYS["emergency"].type == tuple[Emergency, ...]


def test_every_end_port_takes_the_end_actions_and_the_stop_action_adds_continue():
    for leaf in (PlanRoute, BuildMission, EndMission):
        (end,) = [p for p in leaf.ports if p.name == "end"]
        assert end.choices == END_ACTIONS == ("rtl", "land") and end.default == "rtl", leaf
        assert end.expected() == "one of 'rtl', 'land'"
    assert [a.value for a in StopAction] == ["continue", *END_ACTIONS]
    assert StopAction(EndAction.LAND) is StopAction.LAND


def test_a_transfer_says_its_kind():
    board = Board()
    up = board.vehicle.upload_mission([])
    down = board.vehicle.download_mission(mission_type=MISSION)
    assert (up.kind, down.kind) == (TransferKind.UPLOAD, TransferKind.DOWNLOAD)
    assert f"mission {up.kind}" == "mission upload" and down.kind == "download"
