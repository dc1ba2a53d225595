"""The check's tlog reader: it decodes only what the rules read (executive.campaign.logs.UNREAD is skipped), and a
rule must never come to read a type it skips. Here the same flights are checked with every packet decoded."""

from __future__ import annotations

import dataclasses
from pathlib import Path

import pytest

from executive.campaign import invariants
from executive.campaign.flight import CampaignMission, fly
from executive.campaign.logs import OURS, UNREAD, Packet, Tlog, read_tlog
from executive.campaign.schedule import MissionLimits, draw, parse_rates
from executive.campaign.track import track_of
from executive.mavlink.mavutil_v2 import mavutil
from tests.conftest import ROOT

pytestmark = pytest.mark.slow


def _every_packet(path: Path) -> Tlog:
    """The tlog as the check read it before it skipped anything: pymavlink's plain reader, every packet decoded."""
    log = read_tlog(path)  # its whole/problem verdict on the records
    log.packets, log.last_position = [], None
    conn = mavutil.mavlink_connection(str(path), dialect="ardupilotmega", robust_parsing=True)
    try:
        while (msg := conn.recv_match()) is not None:
            if msg.get_type() == "BAD_DATA":
                continue
            if not log.packets:
                log.start = msg._timestamp
            out = (msg.get_srcSystem(), msg.get_srcComponent()) == OURS
            log.packets.append(Packet(msg._timestamp - log.start, out, msg))
            if msg.get_type() == "GLOBAL_POSITION_INT" and not out:
                log.last_position = msg
    finally:
        conn.close()
    return log


def _track(tlog: Tlog) -> dict[str, object]:
    """The vehicle as the rules see it; a packet index (each reader numbers its own packets) as that packet."""
    seen = dataclasses.asdict(track_of(tlog))
    for name in [n for n in seen if n.endswith("_index")]:
        index = seen.pop(name)
        packet = tlog.packets[index] if index is not None else None
        seen[name] = (packet.t, str(packet.msg)) if packet is not None else None
    return seen


# Seed 1's flights 2, 3, 4 and 6: the autopilot's battery failsafe takes over; completed through garbage and a
# refused start; a critical battery after an outage; an upload refused, nothing flown.
@pytest.mark.parametrize("number", [2, 3, 4, 6])
def test_the_check_skipping_unread_telemetry_gives_the_verdict_of_one_that_reads_every_packet(tmp_path,
                                                                                               monkeypatch, number):
    mission = CampaignMission.read(ROOT / "missions" / "survey.yaml")
    spec = draw(1, number, parse_rates("all"), MissionLimits.of(mission.parameters), True, "ardupilot")
    record = fly(mission, spec, tmp_path / "flight")
    skipping = invariants.check_flight(tmp_path / "flight", record["exit_code"], record["summary"], None,
                                       mission.parameters, spec)
    monkeypatch.setattr(invariants, "read_tlog", _every_packet)
    reading_all = invariants.check_flight(tmp_path / "flight", record["exit_code"], record["summary"], None,
                                          mission.parameters, spec)
    assert [v.as_json() for v in skipping.violations] == [v.as_json() for v in reading_all.violations]
    assert skipping.measures == reading_all.measures
    every = _every_packet(tmp_path / "flight" / "flight.tlog")
    assert _track(read_tlog(tmp_path / "flight" / "flight.tlog")) == _track(every)  # what the rules read
    skipped = [p for p in every.packets if p.msg.get_type() in UNREAD]
    assert len(skipped) > len(every.packets) / 3  # the reader did skip most of the position stream


def test_the_positions_read_in_the_same_pass_are_every_global_position_int_of_the_tlog(tmp_path):
    # The fleet's rules read each tlog once: its packets and, for separation, every position (seed 1's flight 4:
    # an outage, then a critical battery).
    mission = CampaignMission.read(ROOT / "missions" / "survey.yaml")
    spec = draw(1, 4, parse_rates("all"), MissionLimits.of(mission.parameters), True, "ardupilot")
    fly(mission, spec, tmp_path / "flight")
    path = tmp_path / "flight" / "flight.tlog"
    once = read_tlog(path, positions=True)
    every = _every_packet(path)
    positions = [(round(every.start + p.t, 6), str(p.msg)) for p in every.packets
                 if p.msg.get_type() == "GLOBAL_POSITION_INT"]
    assert len(positions) > 100
    assert [(round(m._timestamp, 6), str(m)) for m in once.positions] == positions
    assert _track(once) == _track(read_tlog(path)) and read_tlog(path).positions == []
