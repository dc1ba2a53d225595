"""The tick loop: rate, status-change logging, JSON lines, stopping, exit codes."""

import json
import logging
import signal
import subprocess
import sys
import time
from itertools import pairwise

import py_trees
import pytest

from executive.mission.pois import PoiSource
from executive.tree import blackboard
from executive.tree.blackboard import MissionContext
from executive.tree.flight_log import JsonLinesLog
from executive.tree.outcome import EXIT_ABORTED, EXIT_COMPLETED, EXIT_NO_LINK
from executive.tree.runner import EARLY_TICK_BURST, MIN_TICK_GAP_S, Aircraft, Runner
from executive.tree.ticks import TickTiming
from tests.conftest import ROOT, sim_url
from tests.fakes import FakeVehicle, snapshot

Status = py_trees.common.Status
CTX = MissionContext("test", PoiSource(inline=()))


class Scripted(py_trees.behaviour.Behaviour):
    """Returns RUNNING ``running`` times, then ``final``; records terminate()."""

    def __init__(self, name="Scripted", running=3, final=Status.SUCCESS, feedback="working"):
        super().__init__(name)
        self.running, self.final, self.feedback = running, final, feedback
        self.ticks = 0
        self.terminated = []

    def update(self):
        self.ticks += 1
        self.feedback_message = self.feedback
        return Status.RUNNING if self.ticks <= self.running else self.final

    def terminate(self, new_status):
        self.terminated.append(new_status)


class SimClock:
    """The runner's time, kept by the test: ``wait`` jumps to the deadline or to the next scheduled wake."""

    def __init__(self, wakes=()):
        self.t = 0.0
        self.wakes = sorted(wakes)

    def __call__(self):
        return self.t

    def wait(self, event, timeout):
        if event.is_set():
            return True
        target = self.t + timeout
        if self.wakes and self.wakes[0] <= target:
            self.t = self.wakes.pop(0)
            return True
        self.t = target
        return False


def _runner(root, tick_hz=100.0, jsonl=None, snap=None, clock=None, stop_at=None, ctx=CTX):
    """A runner on a simulated clock; ``stop_at``: request a stop once that much time has passed."""
    blackboard.reset()
    clock = clock or SimClock()
    runner = None

    def snapshot_now():
        if stop_at is not None and clock.t >= stop_at:
            runner.request_stop("enough")
        return snap() if snap else snapshot(time=clock.t)

    runner = Runner(root, ctx, Aircraft(snapshot_now, FakeVehicle()), TickTiming(tick_hz, clock, clock.wait),
                    jsonl=jsonl)
    return runner


def test_completed_is_exit_0():
    r = _runner(Scripted(running=2)).run()
    assert (r.result, r.exit_code, r.ticks) == ("completed", EXIT_COMPLETED, 3)


def test_the_summary_reads_a_remapped_output_under_its_own_key():
    """UploadMission: {report: upload_high} once lost upload_s: the runner read /upload by its default name."""
    from behaviours.base import Leaf
    from behaviours.base import Status as LeafStatus
    from executive.mavlink.mission_transfer import TransferResult
    from executive.mission.progress import UploadReport
    from executive.schema.ports import writes

    class Reports(Leaf):
        ports = (writes("report", "upload", "how the upload went", of=UploadReport),)

        def update(self):
            self.bb.report = UploadReport(TransferResult.ACCEPTED, 13, 0.25 if "high" in self.name else 9.0,
                                          True, 0.1)
            return LeafStatus.SUCCESS

    root = py_trees.composites.Sequence("Mission", memory=True, children=[
        Reports("low", report="upload_low"), Reports("high", report="upload_high")])
    r = _runner(root).run()
    assert r.result == "completed" and r.upload_s == 0.25  # the later stage's, under its own key


def test_a_failing_stage_is_exit_1_with_its_feedback():
    root = py_trees.composites.Sequence("Mission", memory=True, children=[
        Scripted("Upload", running=0), Scripted("Arm", running=1, final=Status.FAILURE, feedback="arming refused")])
    r = _runner(root).run()
    assert (r.result, r.exit_code) == ("aborted", EXIT_ABORTED)
    assert r.reason == "Arm: arming refused"


def test_an_emergency_is_exit_1_and_link_lost_exit_3():
    class Fire(py_trees.behaviour.Behaviour):
        def __init__(self, branch):
            super().__init__(branch)
            self.branch = branch
            self.bb = self.attach_blackboard_client()
            self.bb.register_key("emergency", access=py_trees.common.Access.WRITE)
            self.bb.register_key("emergency_detail", access=py_trees.common.Access.WRITE)

        def update(self):
            self.bb.emergency = (self.branch,)
            self.bb.emergency_detail = {self.branch: "because"}
            return Status.SUCCESS

    r = _runner(Fire("battery_low")).run()
    assert (r.exit_code, r.emergency, r.reason) == (EXIT_ABORTED, "battery_low", "battery_low: because")
    r = _runner(Fire("link_lost")).run()
    assert (r.exit_code, r.result, r.emergency) == (EXIT_NO_LINK, "no_link", "link_lost")


def test_an_emergency_before_the_pois_are_read_still_counts_the_missions_pois():
    from executive.mission.files import MissionDocument
    from executive.mission.files.document import FileFormat
    from executive.mission.types import Poi
    pois = tuple(Poi(-30.07 - i * 1e-3, -51.12) for i in range(10))
    ctx = MissionContext("m", PoiSource(inline=pois), {}, MissionDocument(None, FileFormat.INLINE, pois))
    r = _runner(Scripted(running=0), ctx=ctx).run()
    assert r.pois_total == 10 and r.pois_reached == 0  # once 0: the battery fired before ReadPOIs ran


def test_a_stop_during_an_emergency_is_in_the_summarys_reason():
    class Override(py_trees.behaviour.Behaviour):  # the pilot took over; the branch runs on (it watches)
        def __init__(self):
            super().__init__("PilotOverride")
            self.bb = self.attach_blackboard_client()
            self.bb.register_key("emergency", access=py_trees.common.Access.WRITE)
            self.bb.register_key("emergency_detail", access=py_trees.common.Access.WRITE)

        def update(self):
            self.bb.emergency = ("pilot_override",)
            self.bb.emergency_detail = {"pilot_override": "pilot switched to LOITER"}
            return Status.RUNNING

    r = _runner(Override(), stop_at=0.5).run()
    assert r.emergency == "pilot_override" and r.exit_code == EXIT_ABORTED
    assert r.reason == "pilot_override: pilot switched to LOITER; then enough", r.reason


def test_the_summary_gives_the_tick_cost():
    summary = _runner(Scripted(running=4)).run().summary()
    assert set(summary["tick_ms"]) == {"median", "p99", "max"}
    assert 0 <= summary["tick_ms"]["median"] <= summary["tick_ms"]["p99"] <= summary["tick_ms"]["max"]


def test_tick_rate():
    r = _runner(Scripted(running=10**9), tick_hz=20, stop_at=1.0)
    result = r.run()
    assert result.ticks == 21  # t = 0, 0.05, ... 1.0
    times = list(r.tick_times)
    assert [b - a for a, b in pairwise(times)] == pytest.approx([0.05] * 20)


def test_wake_ticks_early_and_keeps_the_regular_schedule():
    r = _runner(Scripted(running=10**9), tick_hz=0.5, clock=SimClock(wakes=[0.7, 1.3]), stop_at=4.0)
    r.run()
    assert list(r.tick_times) == pytest.approx([0.0, 0.7, 1.3, 2.0, 4.0])


def test_a_wake_just_after_a_regular_tick_ticks_at_once():
    r = _runner(Scripted(running=10**9), tick_hz=1, clock=SimClock(wakes=[1.001]), stop_at=2.0)
    r.run()
    assert list(r.tick_times) == pytest.approx([0.0, 1.0, 1.001, 2.0])


def test_early_wakes_never_tick_faster_than_the_ration():
    """A burst of EARLY_TICK_BURST early ticks at once, then one per MIN_TICK_GAP_S."""
    wakes = [0.5 + i * 0.001 for i in range(100)]  # a field flapping every millisecond for 0.1 s
    r = _runner(Scripted(running=10**9), tick_hz=1, clock=SimClock(wakes=wakes), stop_at=1.0)
    r.run()
    times = list(r.tick_times)
    early = [t for t in times if 0.5 <= t < 0.6 + MIN_TICK_GAP_S]
    assert early[:EARLY_TICK_BURST] == pytest.approx([0.5, 0.501, 0.502])
    assert len(early) <= EARLY_TICK_BURST + 0.1 / MIN_TICK_GAP_S + 1
    gaps = [b - a for a, b in zip(early[EARLY_TICK_BURST:], early[EARLY_TICK_BURST + 1:])]
    assert min(gaps) >= MIN_TICK_GAP_S - 1e-9
    assert times[-1] == pytest.approx(1.0)


def test_a_second_change_right_after_the_first_is_served_at_once():
    r = _runner(Scripted(running=10**9), tick_hz=1, clock=SimClock(wakes=[0.3, 0.3005]), stop_at=1.0)
    r.run()
    assert list(r.tick_times) == pytest.approx([0.0, 0.3, 0.3005, 1.0])


def test_status_changes_are_logged_once_each(caplog):
    caplog.set_level(logging.DEBUG, logger="bt_exec.tree")
    _runner(Scripted("Leaf", running=5)).run()
    lines = [(rec.levelname, rec.getMessage()) for rec in caplog.records if rec.getMessage().startswith("Leaf")]
    assert lines == [("INFO", "Leaf started (working)"), ("INFO", "Leaf done (working)")]


def test_at_info_the_operator_sees_stages_not_conditions_composites_or_halts(caplog):
    import py_trees

    class Fine(py_trees.behaviour.Behaviour):  # an emergency condition finding nothing wrong
        branch = "battery_low"

        def update(self):
            return py_trees.common.Status.FAILURE

    root = py_trees.composites.Selector("Top", memory=False,
                                        children=[Fine("BatteryLow"), Scripted("Stage", running=2)])
    caplog.set_level(logging.DEBUG, logger="bt_exec.tree")
    _runner(root).run()
    info = [rec.getMessage() for rec in caplog.records if rec.levelno >= logging.INFO]
    debug = [rec.getMessage() for rec in caplog.records if rec.levelno == logging.DEBUG]
    assert info == ["Stage started (working)", "Stage done (working)"]
    assert "BatteryLow: - -> FAILURE" in debug and any(m.startswith("Top:") for m in debug)


def test_json_lines_only_for_ticks_that_changed(tmp_path):
    path = tmp_path / "run.jsonl"
    snaps = iter([snapshot(time=float(i), battery_remaining_pct=100 - (i >= 4)) for i in range(100)])
    _runner(Scripted("Leaf", running=6), jsonl=JsonLinesLog(open(path, "w")),  # noqa: SIM115 (the run closes it)
            snap=lambda: next(snaps)).run()
    with open(path) as lines:
        records = [json.loads(line) for line in lines]
    header = records[0]["header"]
    assert header["nodes"] == [{"name": "Leaf", "class": "Scripted", "parent": None, "leaf": True, "branch": None}]
    assert "summary" in records[-1] and "time" in records[-1]
    ticks = [rec for rec in records[1:] if "tick" in rec and "summary" not in rec]
    assert [rec["tick"] for rec in ticks] == [1, 4, 7]
    assert ticks[0]["nodes"] == {"Leaf": "RUNNING"} and ticks[0]["feedback"] == {"Leaf": "working"}
    assert ticks[0]["telemetry"]["battery_remaining_pct"] == 100
    assert ticks[1] == {"t": ticks[1]["t"], "time": ticks[1]["time"], "tick": 4, "nodes": {}, "feedback": {},
                        "telemetry": {"battery_remaining_pct": 99}}
    assert abs(ticks[1]["time"] - time.time()) < 60
    assert ticks[2]["nodes"] == {"Leaf": "SUCCESS"}
    assert records[-1]["summary"]["result"] == "completed"
    assert ticks[0]["blackboard"] == {"emergency": []}  # written by the runner before the first tick


def test_stop_terminates_the_running_leaf():
    leaf = Scripted("Upload", running=10**9)
    root = py_trees.composites.Sequence("Mission", memory=True, children=[leaf])
    result = _runner(root, stop_at=0.2).run()
    assert leaf.terminated[-1] == Status.INVALID
    assert (result.exit_code, result.reason) == (EXIT_ABORTED, "enough")
    assert result.ticks == 21  # t = 0 .. 0.2 at 100 Hz, then the stop


def _mission(tmp_path, connect_timeout=20):
    text = (ROOT / "missions" / "survey.yaml").read_text()
    text = text.replace("tree: ../trees/survey.yaml", f"tree: {ROOT / 'trees' / 'survey.yaml'}")
    text = text.replace("file: path.poi", f"file: {ROOT / 'missions' / 'path.poi'}")
    text = text.replace("connect_timeout_s: 30", f"connect_timeout_s: {connect_timeout}")
    p = tmp_path / "survey.yaml"
    p.write_text(text)
    return p


def test_sigterm_stops_cleanly(make_sim, tmp_path):
    sim = make_sim(gps_delay_s=1000)  # WaitStandby runs until we stop it
    log = tmp_path / "run.jsonl"
    proc = subprocess.Popen([sys.executable, "-m", "executive.cli", "run", str(_mission(tmp_path)),
                             "--connect", sim_url(sim), "--log", str(log), "--json"],
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, cwd=ROOT)
    end = time.monotonic() + 20
    while time.monotonic() < end:
        if log.exists() and "WaitStandby" in log.read_text():
            break
        time.sleep(0.05)
    proc.send_signal(signal.SIGTERM)
    out, err = proc.communicate(timeout=20)
    assert proc.returncode == EXIT_ABORTED, err
    summary = json.loads(out)
    assert summary["reason"] == "stopped by SIGTERM"
    with open(log) as lines:
        records = [json.loads(line) for line in lines]
    assert records[-1]["summary"]["result"] == "aborted"
    assert records[-2]["nodes"]["WaitStandby"] == "INVALID"


def test_no_autopilot_is_exit_3(tmp_path, capsys):
    import socket

    from executive.cli.main import main
    s = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
    s.bind(("127.0.0.1", 0))  # a port where nothing answers
    try:
        code = main(["run", str(_mission(tmp_path, connect_timeout=0.5)), "--connect",
                     f"udpout:127.0.0.1:{s.getsockname()[1]}", "--json"])
    finally:
        s.close()
    assert code == EXIT_NO_LINK
    out = json.loads(capsys.readouterr().out)
    assert out["result"] == "no_link" and "no autopilot heartbeat" in out["reason"]
    # Every field README documents, also without a link.
    assert set(out) == {"result", "reason", "exit_code", "pois_total", "pois_reached", "pois_unconfirmed",
                        "pois_done", "resumed_from", "upload_refusals",
                        "emergency", "emergencies", "duration_s", "upload_s", "route", "ticks", "link_outages",
                        "autopilot_reboots", "bad_frames", "tick_ms", "signing", "fence", "landed_at", "changes"}


def test_a_tcp_port_sending_garbage_is_no_link_with_its_bad_frames_counted_once(tmp_path, capsys):
    import os
    import socket
    import threading

    from executive.cli.main import main
    server = socket.socket()
    server.bind(("127.0.0.1", 0))
    server.listen(1)
    done = threading.Event()

    def noise() -> None:
        conn, _ = server.accept()
        with conn:
            while not done.is_set():
                try:
                    conn.sendall(b"\xfd" + os.urandom(300))  # MAVLink 2 start bytes, then nothing that checks out
                except OSError:
                    return
                done.wait(0.01)

    threading.Thread(target=noise, daemon=True).start()
    try:
        code = main(["run", str(_mission(tmp_path, connect_timeout=1.0)), "--connect",
                     f"tcp:127.0.0.1:{server.getsockname()[1]}", "--json"])
    finally:
        done.set()
        server.close()
    out = json.loads(capsys.readouterr().out)
    assert code == EXIT_NO_LINK and out["bad_frames"] > 0, out
    assert f"{out['bad_frames']} bad frames: something other than a MAVLink 2 autopilot" in out["reason"], out
    assert "baud" not in out["reason"]  # no baud rate on TCP


def test_an_early_tick_keeps_the_next_regular_one():
    r = _runner(Scripted(running=10**9), tick_hz=2, clock=SimClock(wakes=[0.1]), stop_at=0.5)
    r.run()
    assert list(r.tick_times) == pytest.approx([0.0, 0.1, 0.5])


def test_a_leaf_that_raises_stops_the_run_cleanly():
    class Broken(Scripted):
        def update(self):
            super().update()
            if self.ticks == 3:
                raise ZeroDivisionError("bug")
            return Status.RUNNING

    other = Scripted("Watch", running=10**9)
    root = py_trees.composites.Parallel("P", policy=py_trees.common.ParallelPolicy.SuccessOnAll(),
                                        children=[other, Broken("Broken")])
    result = _runner(root).run()
    assert result.exit_code == EXIT_ABORTED and "ZeroDivisionError" in result.reason
    assert other.terminated[-1] == Status.INVALID


def test_a_tree_that_changes_nothing_for_a_minute_is_logged_with_its_state(caplog):
    # A run that stalled at 7/10 PoIs for ~110 s until killed (issue 13) left nothing to say where it hung.
    from executive.tree.recorder import STALL_LOG_S
    root = py_trees.composites.Sequence("Mission", memory=True, children=[
        Scripted("Upload", running=0), Scripted("Monitor", running=10**9, feedback="7/10 PoIs reached")])
    with caplog.at_level(logging.INFO, logger="bt_exec.watch"):
        r = _runner(root, tick_hz=10, stop_at=STALL_LOG_S * 2 + 5).run()
    stalls = [rec.getMessage() for rec in caplog.records if "no change in the tree" in rec.getMessage()]
    assert len(stalls) == 2, stalls  # after a minute, and again a minute later
    assert "no change in the tree for 60 s" in stalls[0] and "Monitor" in stalls[0] and "7/10 PoIs" in stalls[0]
    assert any("the tree when stopped" in rec.getMessage() and "Monitor" in rec.getMessage()
               for rec in caplog.records)
    assert r.reason == "enough"


class _Monitoring(py_trees.behaviour.Behaviour):
    """Writes the plan and MonitorMission's progress as it last counted (PoIs 1 and 2 of 4), then runs."""

    def __init__(self, changes=None):
        super().__init__("Monitoring")
        self.changes = changes

    def update(self):
        from executive.mavlink.mission_items import MissionItem
        from executive.mission.types import MissionPlan
        plan = MissionPlan(tuple(MissionItem(16) for _ in range(7)), (2, 3, 4, 5), 6, True)
        if blackboard.read("mission_plan") is None:
            blackboard.write("mission_plan", plan)
            blackboard.write("progress", plan.progress((1, 2, 3), 3))
            if self.changes is not None:
                blackboard.write("mission_changes", self.changes)
        return Status.RUNNING


class _Seen:
    def __init__(self):
        self.progress = []

    def update(self, root, t, outputs):
        self.progress.append(outputs.get("progress"))


@pytest.mark.parametrize("changed", [False, True])
def test_the_progress_shown_is_held_to_a_reach_heard_after_monitor_mission_counted(changed):
    # A fleet's drop-out at its battery_low: the emergency halted MonitorMission at the tick the vehicle reached
    # its next PoI (MISSION_ITEM_REACHED seq 4), so the API showed PoIs 1-2 while the summary said 1-3, and the
    # coordinator handed PoI 3 to a survivor, who flew it again. After an in-flight change the seqs heard are
    # another plan's: nothing is added.
    from executive.mission.changes import ChangeRecord, MissionChanges
    changes = MissionChanges((1, 2, 3, 4), history=(ChangeRecord(5.0, "request 1: add 1 PoI", 6, 7, 3, 2),)) \
        if changed else None
    seen = _Seen()
    runner = _runner(_Monitoring(changes), snap=lambda: snapshot(mission_reached=(1, 2, 3, 4)), stop_at=0.05)
    runner._views.append(seen)
    runner.run()
    shown = seen.progress[-1]
    assert shown.reached == ((1, 2) if changed else (1, 2, 3))
    assert blackboard.read("progress").reached == (1, 2)  # MonitorMission's own output is its own
