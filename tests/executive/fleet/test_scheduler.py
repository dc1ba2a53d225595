"""The stepped fleet's scheduler: actors one at a time, in order, their waits made of steps; a kill ends one."""

import threading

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
