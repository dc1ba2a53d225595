from executive.mission.pause_holds import FLEET, LAPSED, OPERATOR, PauseHolds


def test_each_holder_keeps_its_own_end_and_a_lease_never_shortens_it():
    holds = PauseHolds()
    holds.take(OPERATOR, 0.0, None)
    holds.take(OPERATOR, 1.0, 5.0)  # an operator's lease over its own pause without one
    holds.take(FLEET, 1.0, 10.0)
    assert holds.holders == [FLEET, OPERATOR]
    assert holds.describe(3.0) == "fleet (8 s left), operator (until resumed)"
    assert not holds.lapsed(20.0)  # the fleet's ran out; the operator's is left
    assert holds.holders == [OPERATOR] and holds


def test_the_last_lease_to_run_out_lets_the_vehicle_go_once():
    holds = PauseHolds()
    holds.take(FLEET, 0.0, 10.0)
    holds.take(FLEET, 6.0, 10.0)  # renewed
    assert not holds.lapsed(12.0)
    assert holds.lapsed(16.0) and not holds
    assert not holds.lapsed(30.0)  # nothing left to lapse again


def test_a_release_ends_only_its_holders_hold_and_a_retry_after_a_lapse():
    holds = PauseHolds()
    holds.take(FLEET, 0.0, 10.0)
    holds.take(OPERATOR, 0.0, None)
    assert holds.release(FLEET) == [OPERATOR]
    assert holds.release("someone") == [OPERATOR]
    holds.clear()
    holds.take(LAPSED, 0.0, 2.0)  # a resume after a lease, not shown yet: tried again in 2 s
    assert holds.holders == [] and holds
    assert holds.lapsed(2.0)
    holds.take(OPERATOR, 0.0, None)
    assert not holds.lapsed(1e12)
