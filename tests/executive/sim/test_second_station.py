"""The simulator's second ground station: a mission of its own uploaded through the autopilot's mission protocol,
answered on its own link only, its item 1 set current (what the executive's link then sees is the autopilot's)."""

import pytest
from pymavlink.dialects.v20 import ardupilotmega as mavlink2

from executive.sim.autopilot import SimAutopilot
from executive.sim.faults import FaultError, parse_fault
from executive.sim.second_station import SecondStation
from executive.sim.transport import MemoryTransport
from executive.sim.vehicle_model import Config


def _sent(transport):
    parser = mavlink2.MAVLink(None)
    return [m for chunk in transport.outbox for m in parser.parse_buffer(chunk) or ()]


@pytest.mark.parametrize("autopilot, stored", [("ardupilot", 5), ("px4", 4)])
def test_its_upload_replaces_the_mission_and_sets_item_1_saying_nothing_on_the_executives_link(autopilot, stored):
    transport = MemoryTransport()
    transport.heard = True
    sim = SimAutopilot(transport, Config(gps_delay_s=0, prearm_s=0, boot_s=0), autopilot=autopilot)
    sim.model.home = (sim.model.lat, sim.model.lon, 10.0)
    transport.outbox.clear()
    station = SecondStation(sim)
    assert station.replace_mission(3, 0.0) == mavlink2.MAV_MISSION_ACCEPTED
    # Three waypoints and RTL, and ArduPilot's home slot.
    assert len(sim.model.mission) == stored and sim.model.mission_seq == 1
    assert sim.model.mission[-1].command == mavlink2.MAV_CMD_NAV_RETURN_TO_LAUNCH
    kinds = {m.get_type() for m in _sent(transport)}
    assert not kinds & {"MISSION_ACK", "MISSION_REQUEST", "MISSION_REQUEST_INT", "STATUSTEXT"}, kinds


def test_the_fault_spec():
    assert parse_fault("mission:3@80").value == 3 and parse_fault("mission:3@80").at == 80
    for bad in ("mission:3", "mission:0@5", "mission:x@5", "mission:51@5"):
        with pytest.raises(FaultError):
            parse_fault(bad)
