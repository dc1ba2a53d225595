"""The stepped fleet's scheduler: actors one at a time, in order, their waits made of steps; a kill ends one."""

import threading
from functools import partial

from executive.fleet.scheduler import Scheduler
from executive.schema.clock import SteppedClock


def test_actors_run_one_at_a_time_in_their_order_and_wait_by_steps():
    s = Scheduler(SteppedClock(), 0.025)
    seen, running = [], []

    def actor(name, period):
        def run():
            for _ in range(3):
                running.append(name)
                assert len(running) == 1  # nobody else runs meanwhile
                seen.append((name, round(s.clock.now, 3)))
                running.pop()
                s.sleep(period)
        return run

    s.spawn("a", actor("a", 0.1))
    s.spawn("b", actor("b", 0.05))
    s.run(lambda: all(a.finished for a in s.actors))
    assert seen == [("a", 0.0), ("b", 0.0), ("b", 0.05), ("a", 0.1), ("b", 0.1), ("a", 0.2)]


def test_a_wait_ends_in_the_step_its_event_is_set_and_a_lock_holds_across_waits():
    s = Scheduler(SteppedClock(), 0.025)
    event, lock, order = threading.Event(), s.lock(), []
    s.on_step.append(lambda: event.set() if s.clock.now >= 0.1 else None)

    def waiter():
        with lock:
            order.append(("woken", s.wait(event, 5.0), round(s.clock.now, 3)))

    def second():
        with lock:
            order.append(("second", round(s.clock.now, 3)))

    s.spawn("waiter", waiter)
    s.spawn("second", second)
    s.run(lambda: all(a.finished for a in s.actors))
    assert order == [("woken", True, 0.1), ("second", 0.1)]


def test_a_killed_actor_runs_no_more_and_its_greenlet_ends():
    s = Scheduler(SteppedClock(), 0.025)
    ticks, cleaned = [], []

    def flight():
        try:
            while True:
                ticks.append(s.clock.now)
                s.sleep(0.1)
        finally:
            cleaned.append(True)

    victim = s.spawn("flight", flight)
    s.on_step.append(lambda: s.kill(victim) if s.clock.now >= 0.25 and not victim.killed else None)
    s.run(lambda: victim.finished)
    assert len(ticks) == 3 and cleaned == [True] and victim.error is None
    assert victim.glet is not None and victim.glet.dead


def test_a_whole_file_written_reaches_the_disk_when_flushed_and_at_close(tmp_path):
    s = Scheduler(SteppedClock(), 0.025)
    state = tmp_path / "coordinator.json"
    s.write_whole(state, "first")
    s.write_whole(state, "second")
    assert not state.exists()  # kept in memory: nobody reads it while the fleet flies
    s.flush()
    assert state.read_text() == "second"
    s.write_whole(state, "third")
    assert state.read_text() == "second"
    s.close()
    assert state.read_text() == "third"


def test_each_flight_sees_its_own_blackboard_in_its_turn_at_each_step_and_in_a_call_from_another():
    import py_trees

    s = Scheduler(SteppedClock(), 0.025)
    seen = []

    def flight(name):
        def run():
            board = py_trees.blackboard.Blackboard
            board.storage["/who"] = name
            for _ in range(3):
                s.sleep(0.05)
                seen.append(("own", name, board.storage.get("/who")))
        return run

    a = s.spawn("a", flight("a"), owner="a", board=True)
    b = s.spawn("b", flight("b"), owner="b", board=True)

    def coordinator():
        for _ in range(3):
            for actor in (a, b):
                with s.held_by(actor):
                    seen.append(("call", actor.name, py_trees.blackboard.Blackboard.storage.get("/who")))
            s.sleep(0.05)

    def nested():  # a flight calling into another's: its own blackboard back afterwards
        py_trees.blackboard.Blackboard.storage["/who"] = "c"
        s.sleep(0.025)
        with s.held_by(a):
            seen.append(("nested", "a", py_trees.blackboard.Blackboard.storage.get("/who")))
        seen.append(("own", "c", py_trees.blackboard.Blackboard.storage.get("/who")))

    s.spawn("coordinator", coordinator)
    s.spawn("c", nested, owner="c", board=True)
    def step_each():
        for actor in (a, b):
            if s.clock.now > 0.01:
                s.stepping(actor, partial(stepped, actor.name), 0.025)

    def stepped(name, seconds):
        seen.append(("step", name, py_trees.blackboard.Blackboard.storage.get("/who")))

    s.on_step.append(step_each)
    s.run(lambda: all(x.finished for x in s.actors) or s.clock.now > 1.0)
    assert seen and all(name == who for _, name, who in seen), [x for x in seen if x[1] != x[2]]
    assert {kind for kind, _, _ in seen} == {"own", "call", "nested", "step"}


def test_an_actors_cpu_is_counted_only_where_asked_for():
    def busy(s):
        def run():
            for _ in range(3):
                sum(i * i for i in range(20000))
                s.sleep(0.05)
        return run

    for counts in (False, True):
        s = Scheduler(SteppedClock(), 0.025)
        s.counts_cpu = counts
        actor = s.spawn("busy", busy(s))
        s.run(lambda actor=actor: actor.finished)
        assert (actor.cpu_s > 0) is counts, actor.cpu_s
