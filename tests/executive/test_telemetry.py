"""The telemetry store: link state and outages as the tree sees them, on a clock the test keeps."""

from pymavlink.dialects.v20 import ardupilotmega as mavlink2

from executive.telemetry import TelemetryStore

M = mavlink2
ENCODER = M.MAVLink(None, srcSystem=1, srcComponent=1)


def _heartbeat():
    msg = ENCODER.heartbeat_encode(M.MAV_TYPE_QUADROTOR, M.MAV_AUTOPILOT_ARDUPILOTMEGA,
                                   M.MAV_MODE_FLAG_CUSTOM_MODE_ENABLED, 0, M.MAV_STATE_STANDBY)
    msg.pack(ENCODER)
    return msg


class Clock:
    t = 100.0

    def __call__(self):
        return self.t


def test_an_outage_the_tree_saw_is_counted_without_the_readers_check():
    clock = Clock()
    store = TelemetryStore(link_timeout_s=3.0, clock=clock)
    assert not store.snapshot().link_ok  # no heartbeat yet: not up, and not an outage either
    store.update(_heartbeat())
    assert store.snapshot().link_ok
    clock.t += 3.5
    lost = store.snapshot()
    assert not lost.link_ok and lost.link_outages == 1
    assert store.snapshot().link_outages == 1  # counted once
    store.update(_heartbeat())
    assert store.snapshot().link_ok and store.snapshot().link_outages == 1
    clock.t += 3.5
    assert not store.check_link() and store.snapshot().link_outages == 2


def test_a_short_gap_is_not_an_outage():
    clock = Clock()
    store = TelemetryStore(link_timeout_s=3.0, clock=clock)
    store.update(_heartbeat())
    clock.t += 2.9
    assert store.snapshot().link_ok and store.snapshot().link_outages == 0
