"""The mission and command protocol state machines on a scripted clock: every edge case in milliseconds.

A transfer or a command is driven here as the link's reader thread drives it (each answer through
``on_message``, the timers every few milliseconds through ``on_timer``), but in simulated time against a
scripted autopilot. The same state machines meet real autopilot sides (the simulator, MAVSDK's
MissionRawServer, ArduCopter and PX4 SITL) in test_mission_transfer.py and tests/sitl.
"""

from __future__ import annotations

import heapq
import itertools
from typing import ClassVar

import pytest
from pymavlink.dialects.v20 import ardupilotmega as M

from executive.mavlink.commands import CommandRequest, CommandResult
from executive.mavlink.mission_download import MissionDownload
from executive.mavlink.mission_items import MissionItem
from executive.mavlink.mission_transfer import TransferQueue, TransferResult, TransferStep, TransferTimeouts
from executive.mavlink.mission_upload import MissionUpload
from tests.fakes import US, FakeEndpoint

TIMER_S = 0.005  # the link runs its timers this often while a transfer is under way


def _items(n):
    return [MissionItem.at(M.MAV_CMD_NAV_WAYPOINT, -30.07 - i * 1e-5, -51.12, 40) for i in range(n)]


class ScriptedAutopilot:
    """The autopilot's side, in simulated time: answers what the client sent, after ``latency_s``."""

    latency_s = 0.002

    def __init__(self):
        self.queue = []  # (due, order, message) for the client
        self._order = itertools.count()
        self.got = []

    def answer(self, now, msg, delay=None):
        heapq.heappush(self.queue, (now + (self.latency_s if delay is None else delay), next(self._order), msg))

    def on_message(self, msg, now):  # what the client sent
        self.got.append(msg)

    def on_time(self, now):
        pass

    def of_type(self, kind):
        return [m for m in self.got if m.get_type() == kind]

    # the autopilot's messages, addressed to the executive
    def request(self, seq, legacy=False):
        return (M.MAVLink_mission_request_message if legacy else M.MAVLink_mission_request_int_message)(
            *US, seq, 0)

    def ack(self, kind):
        return M.MAVLink_mission_ack_message(*US, kind, 0)


def drive(exchange, autopilot, endpoint, until=None, limit_s=120.0):
    """Run the reader thread's loop on a simulated clock until the exchange ends (or ``until(t)``)."""
    t, delivered = 0.0, 0
    exchange.start(t)
    while t < limit_s and not exchange.finished and not (until and until(t)):
        while delivered < len(endpoint.sent):
            autopilot.on_message(endpoint.sent[delivered], t)
            delivered += 1
        while autopilot.queue and autopilot.queue[0][0] <= t:
            _, _, msg = heapq.heappop(autopilot.queue)
            exchange.on_message(msg, t)
        autopilot.on_time(t)
        exchange.on_timer(t)
        t = round(t + TIMER_S, 6)
    while delivered < len(endpoint.sent):  # what it sent as it ended (a cancel, a final ack)
        autopilot.on_message(endpoint.sent[delivered], t)
        delivered += 1
    return t


class Silent(ScriptedAutopilot):
    """Answers no mission message."""


class AllAtOnce(ScriptedAutopilot):
    """Asks for every item at once, last first, each twice; never acks."""

    def __init__(self, legacy=False):
        super().__init__()
        self.legacy = legacy

    def on_message(self, msg, now):
        super().on_message(msg, now)
        if msg.get_type() == "MISSION_COUNT":
            for seq in reversed(range(msg.count)):
                for _ in range(2):
                    self.answer(now, self.request(seq, self.legacy))


class ArduCopterLike(ScriptedAutopilot):
    """Takes uploads as ArduCopter 4.1 SITL was seen to: a duplicate item gets INVALID_SEQUENCE and the upload
    stays open, the item is asked for again every ``rerequest_s``; an item with no upload open gets
    MISSION_ERROR. ``lose_request`` drops its first request for that seq; ``lose_final_ack`` its ACCEPTED."""

    def __init__(self, rerequest_s=1.0, lose_request=None, lose_final_ack=False):
        super().__init__()
        self.rerequest_s, self.lose_request, self.lose_final_ack = rerequest_s, lose_request, lose_final_ack
        self.rx = None  # [count, next seq, when last asked]
        self.acks = []

    def _ask(self, now, seq):
        self.rx[2] = now
        if seq == self.lose_request:
            self.lose_request = None
            return
        self.answer(now, self.request(seq, legacy=True))  # ArduCopter asks with MISSION_REQUEST

    def _ack(self, now, kind):
        self.acks.append(kind)
        self.answer(now, self.ack(kind))

    def on_message(self, msg, now):
        super().on_message(msg, now)
        kind = msg.get_type()
        if kind == "MISSION_COUNT":
            self.rx = [msg.count, 0, now]
            self._ask(now, 0)
        elif kind == "MISSION_ITEM_INT":
            if self.rx is None:
                self._ack(now, M.MAV_MISSION_ERROR)
            elif msg.seq != self.rx[1]:
                self._ack(now, M.MAV_MISSION_INVALID_SEQUENCE)
            else:
                self.rx[1] += 1
                if self.rx[1] < self.rx[0]:
                    self._ask(now, self.rx[1])
                else:
                    self.rx = None
                    if self.lose_final_ack:
                        self.acks.append("lost")
                    else:
                        self._ack(now, M.MAV_MISSION_ACCEPTED)

    def on_time(self, now):
        if self.rx is not None and now - self.rx[2] > self.rerequest_s:
            self._ask(now, self.rx[1])


def test_an_upload_goes_in_milliseconds_when_every_answer_comes():
    endpoint, autopilot = FakeEndpoint(), ArduCopterLike()
    up = MissionUpload(endpoint, _items(5))
    t = drive(up, autopilot, endpoint)
    assert up.outcome is TransferResult.ACCEPTED and up.done_items == 5 and up.step is TransferStep.DONE
    assert [m.seq for m in autopilot.of_type("MISSION_ITEM_INT")] == [0, 1, 2, 3, 4]
    assert t < 0.1 and endpoint.handlers == [up] and endpoint.notified == 1


def test_retries_then_timeout_against_a_silent_autopilot():
    endpoint, autopilot = FakeEndpoint(), Silent()
    up = MissionUpload(endpoint, _items(3), timeouts=TransferTimeouts(timeout_s=0.2, item_timeout_s=0.05, retries=3))
    t = drive(up, autopilot, endpoint)
    assert up.outcome is TransferResult.TIMEOUT
    assert len(autopilot.of_type("MISSION_COUNT")) == 4  # the first and 3 retries
    assert t == pytest.approx(0.8, abs=0.02)  # 4 x timeout_s


@pytest.mark.parametrize("legacy, legacy_items", [(False, False), (True, False), (True, True)])
def test_out_of_order_duplicate_and_legacy_requests_are_served(legacy, legacy_items):
    endpoint, autopilot = FakeEndpoint(), AllAtOnce(legacy)
    up = MissionUpload(endpoint, _items(4), timeouts=TransferTimeouts(timeout_s=0.3, item_timeout_s=0.3, retries=0,
                                                                      legacy_items=legacy_items))
    drive(up, autopilot, endpoint)
    kind = "MISSION_ITEM" if legacy_items else "MISSION_ITEM_INT"
    assert sorted(m.seq for m in autopilot.of_type(kind)) == [0, 0, 1, 1, 2, 2, 3, 3]
    if legacy_items:
        item = next(m for m in autopilot.of_type("MISSION_ITEM") if m.seq == 1)
        assert item.x == pytest.approx(-30.07001, abs=1e-6)  # float degrees in the legacy message
    assert up.outcome is TransferResult.TIMEOUT  # this autopilot never acks


def test_cancel_tells_the_autopilot():
    endpoint, autopilot = FakeEndpoint(), Silent()
    up = MissionUpload(endpoint, _items(3))
    drive(up, autopilot, endpoint, until=lambda t: t >= 0.1)
    up.cancel(0.1)
    assert up.outcome is TransferResult.CANCELLED and up.finished
    assert [m.type for m in endpoint.of_type("MISSION_ACK")] == [M.MAV_MISSION_OPERATION_CANCELLED]
    up.cancel(0.2)  # a second cancel sends nothing more
    assert len(endpoint.of_type("MISSION_ACK")) == 1


def test_a_lost_request_answered_by_invalid_sequence_costs_no_retries():
    # The request for item 3 is lost; the resent item 2 draws INVALID_SEQUENCE every item timeout until the
    # autopilot asks again, after longer than the retries alone would last (5 x 0.25 s).
    endpoint, autopilot = FakeEndpoint(), ArduCopterLike(rerequest_s=1.6, lose_request=3)
    up = MissionUpload(endpoint, _items(6))
    t = drive(up, autopilot, endpoint)
    assert up.outcome is TransferResult.ACCEPTED, up.detail
    assert up.out_of_sequence_acks >= 5
    assert t == pytest.approx(1.6, abs=0.1)  # the autopilot's own re-request brought it through


def test_a_silent_autopilot_still_times_out_however_the_retries_are_refunded():
    endpoint, autopilot = FakeEndpoint(), ArduCopterLike(rerequest_s=60, lose_request=3)
    up = MissionUpload(endpoint, _items(6), timeouts=TransferTimeouts(timeout_s=0.3, item_timeout_s=0.1, retries=2))
    drive(up, autopilot, endpoint)
    assert up.outcome is TransferResult.TIMEOUT and not up.last_item_requested
    assert up.seconds == pytest.approx(up.stall_s, abs=0.15)  # no progress for stall_s (0.3 x 3)


def test_a_lost_final_ack_answered_by_mission_error_is_left_to_the_read_back():
    endpoint, autopilot = FakeEndpoint(), ArduCopterLike(lose_final_ack=True)
    up = MissionUpload(endpoint, _items(4))
    drive(up, autopilot, endpoint)
    assert up.outcome is TransferResult.TIMEOUT and up.last_item_requested
    assert "final MISSION_ACK was lost" in up.detail and autopilot.acks == ["lost", M.MAV_MISSION_ERROR]
    assert up.seconds == pytest.approx(1.5, abs=0.05)  # one resend of the last item after timeout_s, not five


def test_a_refusal_names_the_item_it_answers():
    class RefusesItem2(ArduCopterLike):
        def on_message(self, msg, now):
            if msg.get_type() == "MISSION_ITEM_INT" and msg.seq == 2:
                self.got.append(msg)
                self.answer(now, self.ack(M.MAV_MISSION_UNSUPPORTED))
                return
            super().on_message(msg, now)

    endpoint, autopilot = FakeEndpoint(), RefusesItem2()
    up = MissionUpload(endpoint, _items(4))
    drive(up, autopilot, endpoint)
    assert up.outcome is TransferResult.UNSUPPORTED and up.refused_seq == 2
    assert up.detail == "refused at item 2 (NAV_WAYPOINT, frame 6)"


def test_an_early_accepted_is_incomplete_and_answers_for_others_are_ignored():
    class Early(ScriptedAutopilot):
        def on_message(self, msg, now):
            super().on_message(msg, now)
            if msg.get_type() == "MISSION_COUNT":
                self.answer(now, M.MAVLink_mission_ack_message(255, 190, M.MAV_MISSION_NO_SPACE, 0))  # to QGC
                self.answer(now, M.MAVLink_mission_ack_message(*US, M.MAV_MISSION_NO_SPACE, 2))  # rally's
                self.answer(now, self.request(0), delay=0.004)
            elif msg.get_type() == "MISSION_ITEM_INT":
                self.answer(now, self.ack(M.MAV_MISSION_ACCEPTED))

    endpoint = FakeEndpoint()
    up = MissionUpload(endpoint, _items(3))
    drive(up, Early(), endpoint)
    assert up.outcome is TransferResult.INCOMPLETE


def test_a_download_asks_again_for_what_was_lost_and_acks_at_the_end():
    stored = _items(4)

    class Board(ScriptedAutopilot):
        lost: ClassVar[set[int]] = {2}  # one board per test: the class is made in it

        def on_message(self, msg, now):
            super().on_message(msg, now)
            kind = msg.get_type()
            if kind == "MISSION_REQUEST_LIST":
                self.answer(now, M.MAVLink_mission_count_message(*US, len(stored), 0))
                self.answer(now, M.MAVLink_mission_count_message(*US, len(stored), 0), delay=0.003)  # a duplicate
            elif kind == "MISSION_REQUEST_INT":
                if msg.seq in self.lost:
                    self.lost.discard(msg.seq)
                    return
                self.answer(now, stored[msg.seq].encode(endpoint.mav, *US, msg.seq, False))

    endpoint = FakeEndpoint()
    down = MissionDownload(endpoint, timeouts=TransferTimeouts(item_timeout_s=0.1))
    board = Board()
    t = drive(down, board, endpoint)
    assert down.ok and [it.x for it in down.items] == [it.x for it in stored]
    assert [m.seq for m in board.of_type("MISSION_REQUEST_INT")] == [0, 1, 2, 2, 3]
    assert [m.type for m in board.of_type("MISSION_ACK")] == [M.MAV_MISSION_ACCEPTED]
    assert 0.1 <= t < 0.2  # one item timeout for the lost answer, and a few round trips of 5 ms


def test_a_download_outlives_the_error_ack_a_late_upload_item_drew():
    # dup:0.5 under load: the upload's last item, sent twice, reached the autopilot after its final ACK; ArduCopter
    # answered it with MISSION_ACK(ERROR) just as the read-back began, and the read-back ended on it.
    stored = _items(2)

    class Board(ScriptedAutopilot):
        def on_message(self, msg, now):
            super().on_message(msg, now)
            kind = msg.get_type()
            if kind == "MISSION_REQUEST_LIST":
                if len(self.of_type("MISSION_REQUEST_LIST")) == 1:
                    self.answer(now, self.ack(M.MAV_MISSION_ERROR), delay=0.0)  # the stray, before the count
                self.answer(now, M.MAVLink_mission_count_message(*US, len(stored), 0))
            elif kind == "MISSION_REQUEST_INT":
                self.answer(now, stored[msg.seq].encode(endpoint.mav, *US, msg.seq, False))

    endpoint = FakeEndpoint()
    down = MissionDownload(endpoint, timeouts=TransferTimeouts(item_timeout_s=0.1))
    drive(down, Board(), endpoint)
    assert down.ok and len(down.items) == 2


def test_a_download_refused_for_good_ends_and_says_so():
    class Refuses(ScriptedAutopilot):
        def on_message(self, msg, now):
            super().on_message(msg, now)
            if msg.get_type() == "MISSION_REQUEST_LIST":
                self.answer(now, self.ack(M.MAV_MISSION_DENIED))

    endpoint = FakeEndpoint()
    down = MissionDownload(endpoint, timeouts=TransferTimeouts(item_timeout_s=0.1))
    drive(down, Refuses(), endpoint)
    assert down.finished and down.outcome is TransferResult.DENIED


def test_one_transfer_at_a_time_the_next_begins_when_the_first_ends():
    endpoint, queue = FakeEndpoint(), TransferQueue()
    first = MissionUpload(endpoint, _items(2), queue=queue)
    second = MissionDownload(endpoint, queue=queue)
    first.start(0.0)
    second.start(0.0)
    assert second.step is TransferStep.IDLE and queue.busy
    assert [m.get_type() for m in endpoint.sent] == ["MISSION_COUNT"]
    first.cancel(0.1)
    assert second.step is TransferStep.LIST
    assert [m.get_type() for m in endpoint.sent] == ["MISSION_COUNT", "MISSION_ACK", "MISSION_REQUEST_LIST"]
    second.cancel(0.2)
    assert not queue.busy


class Commands(ScriptedAutopilot):
    """Answers COMMAND_LONG with the results in ``script`` (None: no answer), one per try."""

    def __init__(self, *script, delay=0.01):
        super().__init__()
        self.script, self.delay = list(script), delay

    def on_message(self, msg, now):
        super().on_message(msg, now)
        if msg.get_type() == "COMMAND_LONG" and self.script:
            for result in self.script.pop(0) or ():
                self.answer(now, M.MAVLink_command_ack_message(msg.command, result, 0, 0, *US), self.delay)


def test_a_command_is_resent_with_its_confirmation_counted_up_then_times_out():
    endpoint, autopilot = FakeEndpoint(), Commands()
    req = CommandRequest(endpoint, M.MAV_CMD_COMPONENT_ARM_DISARM, (1,), timeout_s=0.2, retries=2)
    t = drive(req, autopilot, endpoint)
    assert req.result is CommandResult.TIMEOUT
    assert [m.confirmation for m in autopilot.of_type("COMMAND_LONG")] == [0, 1, 2]
    assert t == pytest.approx(0.6, abs=0.02)


def test_in_progress_keeps_a_command_waiting_past_its_timeout():
    endpoint = FakeEndpoint()
    autopilot = Commands([M.MAV_RESULT_IN_PROGRESS], delay=0.01)
    req = CommandRequest(endpoint, M.MAV_CMD_NAV_TAKEOFF, timeout_s=0.1, retries=0)
    drive(req, autopilot, endpoint, until=lambda t: t >= 1.0)
    assert not req.finished  # IN_PROGRESS extends the wait (3 s), no resend
    req.on_message(M.MAVLink_command_ack_message(M.MAV_CMD_NAV_TAKEOFF, M.MAV_RESULT_ACCEPTED, 0, 0, *US), 1.01)
    assert req.accepted and len(autopilot.of_type("COMMAND_LONG")) == 1


@pytest.mark.parametrize("answers, result", [
    ([M.MAV_RESULT_ACCEPTED, M.MAV_RESULT_TEMPORARILY_REJECTED], CommandResult.TEMPORARILY_REJECTED),
    ([M.MAV_RESULT_ACCEPTED], CommandResult.ACCEPTED),
])
def test_px4s_second_ack_decides_within_its_window(answers, result):
    """PX4 answers DO_SET_MODE ACCEPTED at once and then the real result: the second ack, if it comes, wins."""
    endpoint = FakeEndpoint()
    autopilot = Commands(answers, delay=0.01)
    req = CommandRequest(endpoint, M.MAV_CMD_DO_SET_MODE, (29, 4, 4), second_ack_s=0.3)
    t = drive(req, autopilot, endpoint)
    assert req.result is result
    assert t == pytest.approx(0.01 if len(answers) > 1 else 0.31, abs=0.01)


def test_an_unknown_mav_result_is_failed_and_an_ack_for_another_command_is_not_ours():
    endpoint = FakeEndpoint()
    autopilot = Commands([42])
    autopilot.answer(0.0, M.MAVLink_command_ack_message(M.MAV_CMD_NAV_LAND, M.MAV_RESULT_ACCEPTED, 0, 0, *US))
    req = CommandRequest(endpoint, M.MAV_CMD_COMPONENT_ARM_DISARM, (1,))
    drive(req, autopilot, endpoint)
    assert req.result is CommandResult.FAILED
