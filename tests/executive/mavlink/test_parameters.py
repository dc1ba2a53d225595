"""The parameter protocol for one parameter (executive.mavlink.parameters), against a fake endpoint."""

from __future__ import annotations

import struct

from pymavlink.dialects.v20 import ardupilotmega as mavlink

from executive.mavlink.parameters import ParameterRequest, ParamResult, decode, encode
from tests.fakes import FakeEndpoint

INT8, INT32, REAL32 = mavlink.MAV_PARAM_TYPE_INT8, mavlink.MAV_PARAM_TYPE_INT32, mavlink.MAV_PARAM_TYPE_REAL32


def _value(ep: FakeEndpoint, name: str, wire: float, kind: int):
    msg = ep.mav.param_value_encode(name.encode(), wire, kind, 900, 3)
    msg.pack(ep.mav)  # as received: fields filled in
    return msg


def test_a_parameter_right_already_is_read_and_never_written():
    ep = FakeEndpoint()
    req = ParameterRequest(ep, "FENCE_ENABLE", 1.0).start(0.0)
    (read,) = ep.sent
    assert read.get_type() == "PARAM_REQUEST_READ" and read.param_id == "FENCE_ENABLE" and read.param_index == -1
    req.on_message(_value(ep, "FENCE_ALT_MAX", 100.0, REAL32), 0.1)  # another one's answer
    assert not req.finished
    req.on_message(_value(ep, "FENCE_ENABLE", 1.0, INT8), 0.1)
    assert (req.result, req.before, req.value_now) == (ParamResult.UNCHANGED, 1.0, 1.0)
    assert [m.get_type() for m in ep.sent] == ["PARAM_REQUEST_READ"] and ep.notified == 1


def test_a_different_value_is_set_with_its_type_and_confirmed():
    ep = FakeEndpoint()
    req = ParameterRequest(ep, "FENCE_RADIUS", 800.0).start(0.0)
    req.on_message(_value(ep, "FENCE_RADIUS", 150.0, REAL32), 0.1)
    assert not req.finished
    (_read, write) = ep.sent
    assert write.get_type() == "PARAM_SET" and write.param_value == 800.0 and write.param_type == REAL32
    req.on_message(_value(ep, "FENCE_RADIUS", 800.0, REAL32), 0.2)
    assert (req.result, req.before, req.value_now) == (ParamResult.WRITTEN, 150.0, 800.0)


def test_a_value_the_autopilot_keeps_its_own_against_is_refused():
    ep = FakeEndpoint()
    req = ParameterRequest(ep, "FENCE_RADIUS", 5.0).start(0.0)
    req.on_message(_value(ep, "FENCE_RADIUS", 150.0, REAL32), 0.1)
    req.on_message(_value(ep, "FENCE_RADIUS", 150.0, REAL32), 0.2)  # its PARAM_VALUE after the PARAM_SET
    assert (req.result, req.value_now) == (ParamResult.REFUSED, 150.0)


def test_an_unanswered_read_is_resent_then_times_out():
    ep = FakeEndpoint()
    req = ParameterRequest(ep, "NO_SUCH", 1.0, timeout_s=1.0, retries=2).start(0.0)
    for t in (0.5, 1.0, 2.0, 3.0):
        req.on_timer(t)
    assert req.result is ParamResult.TIMEOUT
    assert [m.get_type() for m in ep.sent] == ["PARAM_REQUEST_READ"] * 3


def test_by_default_a_read_is_tried_eight_times_a_second_apart_then_times_out():
    # A lossy radio (15 % each way) loses one round trip in four: four tries failed before arming in a campaign.
    ep = FakeEndpoint()
    req = ParameterRequest(ep, "RTL_RETURN_ALT", 45.0).start(0.0)
    for t in range(1, 8):
        req.on_timer(t + 0.01)
    assert not req.finished and [m.get_type() for m in ep.sent] == ["PARAM_REQUEST_READ"] * 8
    req.on_message(_value(ep, "RTL_RETURN_ALT", 15.0, REAL32), 7.5)  # the eighth answered: then written
    assert [m.get_type() for m in ep.sent][-1] == "PARAM_SET"
    req.on_message(_value(ep, "RTL_RETURN_ALT", 45.0, REAL32), 7.6)
    assert req.result is ParamResult.WRITTEN
    unanswered = ParameterRequest(FakeEndpoint(), "NO_SUCH").start(0.0)
    for t in range(1, 9):
        unanswered.on_timer(t + 0.01)
    assert unanswered.result is ParamResult.TIMEOUT


def test_a_lost_set_is_resent():
    ep = FakeEndpoint()
    req = ParameterRequest(ep, "FENCE_TYPE", 7.0, timeout_s=1.0).start(0.0)
    req.on_message(_value(ep, "FENCE_TYPE", 3.0, INT8), 0.1)
    req.on_timer(1.2)
    assert [m.get_type() for m in ep.sent] == ["PARAM_REQUEST_READ", "PARAM_SET", "PARAM_SET"]
    req.on_message(_value(ep, "FENCE_TYPE", 7.0, INT8), 1.3)
    assert req.result is ParamResult.WRITTEN


def test_px4_integers_travel_bytewise():
    # Measured on PX4 1.17 SITL: GF_ACTION 2 reads as param_value 2.8e-45 with type INT32.
    wire = struct.unpack("<f", struct.pack("<i", 2))[0]
    assert decode(wire, INT32, bytewise=True) == 2.0
    assert encode(3.0, INT32, bytewise=True) == struct.unpack("<f", struct.pack("<i", 3))[0]
    assert decode(3.0, INT8, bytewise=False) == 3.0 and encode(3.0, INT8, bytewise=False) == 3.0
    ep = FakeEndpoint()
    req = ParameterRequest(ep, "GF_ACTION", 3.0, bytewise=True).start(0.0)
    req.on_message(_value(ep, "GF_ACTION", wire, INT32), 0.1)
    assert ep.sent[-1].param_value == encode(3.0, INT32, True) and ep.sent[-1].param_type == INT32
    req.on_message(_value(ep, "GF_ACTION", encode(3.0, INT32, True), INT32), 0.2)
    assert (req.result, req.before, req.value_now) == (ParamResult.WRITTEN, 2.0, 3.0)
