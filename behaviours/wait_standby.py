"""WaitStandby: wait until the autopilot is ready to arm."""

from __future__ import annotations

from behaviours.base import Leaf, Status
from executive.schema.ports import Port, writes
from executive.vehicle.readiness import not_ready_reason


class WaitStandby(Leaf):
    """Waits until the autopilot reports standby and is ready to arm.

    Ready means: HEARTBEAT system_status MAV_STATE_STANDBY, a GPS_RAW_INT fix
    of at least ``min_fix_type`` (3 = 3D), a position, and an EKF_STATUS_REPORT
    with attitude and absolute position where the autopilot sends one.

    A vehicle already armed when the link first shows it (bt-exec restarted
    in the air, or a pilot armed it) is not waited for: ``in_flight_at_start``
    is set once its position and home are known (what the route is planned
    from), and the stages after this one upload nothing and arm nothing.

    Reads ``telemetry``. Writes ``in_flight_at_start``.

    RUNNING: not ready (the feedback says what is missing, and the last
    ``PreArm:`` line). SUCCESS: ready, or already armed. FAILURE: not ready after ``timeout_s``.
    """

    ports = (
        Port("timeout_s", float, 120.0, "give up after this long", minimum=0.0),
        Port("min_fix_type", int, 3, "GPS_FIX_TYPE needed (3 = 3D)", minimum=0, maximum=8),
        Port("require_ekf", bool, True, "require a healthy EKF where EKF_STATUS_REPORT is sent"),
        writes("in_flight", "in_flight_at_start", of=bool, doc="the vehicle was armed when first seen"),
    )

    def initialise(self) -> None:
        self._started = self.now
        self.feedback_message = "waiting for the autopilot"

    def update(self) -> Status:
        t = self.telemetry
        if t.link_ok and t.armed:
            self.bb.in_flight = True
            if t.has_position and t.home is not None:  # what the route and the mission are planned from
                self.feedback_message = f"already armed ({t.mode}): attaching; nothing will be uploaded or armed"
                return Status.SUCCESS
            self.feedback_message = f"already armed ({t.mode}): waiting for its position and home"
            if self.timed_out(self._started, self.p.timeout_s, "armed, but no position and home"):
                return Status.FAILURE
            return Status.RUNNING
        reason = not_ready_reason(t, self.p.min_fix_type, self.p.require_ekf)
        if reason is None:
            self.bb.in_flight = False
            self.feedback_message = "autopilot ready"
            return Status.SUCCESS
        prearm = t.last_prearm()
        self.feedback_message = f"waiting: {reason}" + (f" ({prearm})" if prearm else "")
        if self.timed_out(self._started, self.p.timeout_s, "not ready"):
            self.feedback_message += f": {reason}"
            return Status.FAILURE
        return Status.RUNNING
