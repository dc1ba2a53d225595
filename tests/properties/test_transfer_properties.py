"""The mission upload client fed random and adversarial answers (issue 13): wrong and repeated seqs, early and
refusing ACKs, answers for another system or mission type, at random times. It never raises, reports ACCEPTED
only when the autopilot asked for every item and then accepted, and always ends within its timeout budget."""

from __future__ import annotations

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from pymavlink.dialects.v20 import ardupilotmega as M

from executive.mavlink.mission_items import MissionItem
from executive.mavlink.mission_transfer import TransferResult, TransferTimeouts
from executive.mavlink.mission_upload import MissionUpload
from tests.fakes import US, FakeEndpoint

pytestmark = pytest.mark.timeout(300)
ACKS = [M.MAV_MISSION_ACCEPTED, M.MAV_MISSION_ERROR, M.MAV_MISSION_INVALID_SEQUENCE, M.MAV_MISSION_NO_SPACE,
        M.MAV_MISSION_DENIED, M.MAV_MISSION_OPERATION_CANCELLED, M.MAV_MISSION_UNSUPPORTED_FRAME]


def _message(kind, seq, ack, target, mission_type):
    ts, tc = target
    if kind == "request_int":
        return M.MAVLink_mission_request_int_message(ts, tc, seq, mission_type)
    if kind == "request":
        return M.MAVLink_mission_request_message(ts, tc, seq, mission_type)
    if kind == "ack":
        return M.MAVLink_mission_ack_message(ts, tc, ack, mission_type)
    return M.MAVLink_mission_count_message(ts, tc, seq, mission_type)  # not for an upload: ignored


answers = st.lists(st.tuples(
    st.floats(0.0, 2.0),  # seconds after the previous answer
    st.sampled_from(["request_int", "request_int", "request", "ack", "count"]),
    st.integers(0, 12),  # seq (the upload has 1 to 8 items: some are out of range)
    st.sampled_from(ACKS),
    st.sampled_from([US, US, US, (0, 0), (7, 1), (1, 99)]),  # to us, broadcast, another system or component
    st.sampled_from([0, 0, 0, 1, 2]),  # mission type: 0 is ours
), max_size=40)


@settings(max_examples=1500, deadline=None)
@given(n=st.integers(1, 8), script=answers, retries=st.integers(0, 5))
def test_the_upload_client_never_raises_never_lies_and_always_ends(n, script, retries):
    timeouts = TransferTimeouts(timeout_s=0.3, item_timeout_s=0.1, retries=retries)
    link = FakeEndpoint()
    up = MissionUpload(link, [MissionItem.at(16, -30.07 + i * 1e-4, -51.12, 20) for i in range(n)],
                       timeouts=timeouts)
    t = 0.0
    up.start(t)
    asked, accepted_after_all, progress_at = set(), False, 0.0
    for dt, kind, seq, ack, target, mtype in script:
        # The timers run as the link's reader runs them: every few ms between answers.
        end = t + dt
        while t < end and not up.finished:
            t = min(end, t + 0.02)
            up.on_timer(t)
        if up.finished:
            break
        msg = _message(kind, seq, ack, target, mtype)
        ours = mtype == 0 and link.addressed_to_us(msg)
        if ours and kind.startswith("request") and seq < n:
            if seq not in asked and seq > max(asked, default=-1):
                progress_at = t
            asked.add(seq)
        if ours and kind == "ack" and ack == M.MAV_MISSION_ACCEPTED and max(asked, default=-1) == n - 1:
            accepted_after_all = True
        up.on_message(msg, t)
    # Then silence: it must end by itself, within its budget from the last progress.
    budget_end = max(t, progress_at) + up.stall_s + timeouts.timeout_s * (retries + 2)
    while not up.finished and t < budget_end + 1.0:
        t += 0.02
        up.on_timer(t)
    assert up.finished, f"still in step {up.step} at {t:.2f} s"
    assert up.ended_at is not None and up.ended_at <= budget_end + 0.05
    assert isinstance(up.outcome, TransferResult)
    if up.outcome is TransferResult.ACCEPTED:
        assert accepted_after_all and asked >= {n - 1}, (asked, script)
        assert up.done_items == n
    # Every item it sent was one the autopilot asked for (or a resend of the last one asked for).
    sent_seqs = {m.seq for m in link.sent if m.get_type() in ("MISSION_ITEM_INT", "MISSION_ITEM")}
    assert sent_seqs <= asked, (sent_seqs, asked)
