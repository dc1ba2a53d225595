"""Telemetry of the one autopilot the executive flies.

The link's reader thread feeds :class:`TelemetryStore` with every message from
the autopilot; the runner copies a :class:`Snapshot` out of it before each tick,
so every behaviour in a tick sees the same, consistent picture.
"""

from __future__ import annotations

import operator
import threading
from collections.abc import Callable
from typing import Any

from pymavlink.dialects.v20 import ardupilotmega as mavlink

from executive.mavlink.heard import HeardTelemetry
from executive.mavlink.link_state import LinkChange, LinkState
from executive.mavlink.quirks import link_quirks
from executive.mavlink.snapshot import Snapshot
from executive.schema.clock import monotonic

STATUSTEXT_KEPT = 20
STATUSTEXT_CHUNK = 50  # STATUSTEXT.text is char[50]
STATUSTEXT_IDS_KEPT = 8  # long texts whose chunks are still coming in

# Fields whose change is safety-relevant: the runner is woken early for them. Not the voltage: it changes
# with every SYS_STATUS, and its thresholds hold for a debounce (seconds) before they act.
SAFETY_FIELDS = (
    "armed",
    "mode",
    "battery_remaining_pct",
    "landed_state",
    "gps_fix_type",
)
_safety_fields = operator.attrgetter(*SAFETY_FIELDS)

NO_MISSION_ITEM = 65535  # MISSION_CURRENT.seq / total UINT16_MAX
REBOOT_BACK_MS = 2000  # the autopilot's time since boot going back by more than this: it rebooted


STALE_REACHED_S = 12.0  # PX4's resends of a reached seq last about 10 s
PLAN_RECEIVED = "Flight plan received"  # ArduPilot's STATUSTEXT at the end of a mission upload
OWN_PLAN_S = 5.0  # a "Flight plan received" this long after our own upload's MISSION_ACK is still ours
OWN_UPLOAD_OPEN_S = 60.0  # an upload of ours that never got its MISSION_ACK is over (timed out) after this


class TelemetryStore:
    """Thread-safe live telemetry, written by the link's reader thread.

    ``on_safety_change`` is called (outside the lock) when a field in
    :data:`SAFETY_FIELDS` changes, so the runner can tick early.
    """

    def __init__(self, link_timeout_s: float = 3.0, clock: Callable[[], float] = monotonic):
        self._lock = threading.Lock()
        self._clock = clock
        self._heard = HeardTelemetry()
        self._reached: list[int] = []
        self._reached_set: set[int] = set()
        self._stale: set[int] = set()  # reached in the mission replaced, while PX4 may still be resending them
        self._stale_until = 0.0
        self._texts: list[str] = []
        self._chunks: dict[int, dict[int, str]] = {}  # STATUSTEXT id -> chunk_seq -> text
        self._link = LinkState(link_timeout_s)
        self._boot_ms: int | None = None
        self._own_upload_open = False  # an upload of our mission is under way: its "Flight plan received" is ours
        self._own_upload_acked: float | None = None
        self._own_plan_pending = False  # the "Flight plan received" of our upload is still to come
        self._own_upload_count = 0
        self._rebooted = False
        self.on_safety_change: Callable[[], None] | None = None

    # -- writes (reader thread) --------------------------------------------
    def note_bad_frames(self, count: int) -> None:
        with self._lock:
            self._heard.bad_frames = count

    def set_identity(self, sysid: int, compid: int, autopilot: int, vehicle_type: int) -> None:
        with self._lock:
            h = self._heard
            h.target_system, h.target_component, h.mav_autopilot, h.vehicle_type = \
                sysid, compid, autopilot, vehicle_type

    def update(self, msg: Any) -> None:
        """Fold one message from the autopilot into the store."""
        kind = msg.get_type()
        handler = _HANDLERS.get(kind)
        if handler is None:
            return
        with self._lock:
            before = _safety_fields(self._heard)
            was_up = self._link.up
            handler(self, msg)
            after = _safety_fields(self._heard)
            now_up = self._link.up
        if (before != after or was_up != now_up) and self.on_safety_change:
            self.on_safety_change()

    def check_link(self) -> list[LinkChange]:
        """Called periodically by the reader thread: notices heartbeat loss. Returns the link's changes since the
        last call (:meth:`take_link_changes`)."""
        with self._lock:
            lost = self._link.check(self._clock())
            changes = self._link.take_changes()
        if lost and self.on_safety_change:
            self.on_safety_change()
        return changes

    def take_link_changes(self) -> list[LinkChange]:
        """The link's changes not taken yet, in order (a snapshot may have noticed a loss)."""
        with self._lock:
            return self._link.take_changes()

    @property
    def link_up(self) -> bool:
        """The link's state now (the link asks for streams only while it is up)."""
        with self._lock:
            return self._link.up

    def note_own_mission_write(self, upload: int | None = None) -> None:
        """The executive writes the mission on board: an upload (``upload``) of its own starts, or it sends the
        vehicle to an item (MISSION_SET_CURRENT, MISSION_START, the mission's mode). What the autopilot says of
        the mission next is ours. ``upload`` is the upload's item count."""
        with self._lock:
            h = self._heard
            h.own_mission_writes += 1
            h.own_mission_write_time = self._clock()
            if upload is not None:
                self._own_upload_open = self._own_plan_pending = True
                self._own_upload_count = upload
                h.own_upload_refused = False

    def forget_mission_progress(self) -> None:
        """A new mission was uploaded: reached items of the old one no longer count."""
        with self._lock:
            # PX4 sends each reached seq about 10 times, ~1 s apart (../shared/px4-sitl/README.md): those of the
            # mission replaced are not the new one's. A new item of the same seq reached in that time is
            # counted when MISSION_CURRENT goes past it.
            if link_quirks(self._heard.mav_autopilot).resends_reached and self._reached:
                self._stale = {self._reached[-1]}  # the one it resends (ArduPilot sends each once)
                self._stale_until = self._clock() + STALE_REACHED_S
            self._reached.clear()
            self._reached_set.clear()
            self._heard.mission_current_seq = None

    # -- reads (runner) ------------------------------------------------------
    def snapshot(self) -> Snapshot:
        with self._lock:
            now = self._clock()
            # A snapshot notices a loss too (the link acts on it at its next check): an outage the tree saw is
            # always counted, however short.
            self._link.check(now)
            values: dict[str, Any] = dict(self._heard.__dict__)
            values.update(
                time=now,
                heartbeat_age_s=self._link.age(now),
                link_ok=self._link.up,
                link_outages=self._link.outages,
                mission_reached=tuple(self._reached),
                statustext=tuple(self._texts),
            )
            if self._own_upload_open and now - (self._heard.own_mission_write_time or 0.0) \
                    >= OWN_UPLOAD_OPEN_S:  # never acked: over, and what it left on board is not known
                values["own_upload_refused"] = True
            else:
                values["own_upload_open"] = self._own_upload_open
        return Snapshot.of(values)

    # -- per-message folding (called with the lock held) ----------------------
    def _heartbeat(self, m: Any) -> None:
        h = self._heard
        self._link.heartbeat(self._clock())
        h.heartbeats += 1
        h.system_status = m.system_status
        h.base_mode = m.base_mode
        h.custom_mode = m.custom_mode
        h.armed = bool(m.base_mode & mavlink.MAV_MODE_FLAG_SAFETY_ARMED)
        from executive.mavlink.mavutil_v2 import (
            mavutil,  # loaded by the link already; `check` never needs it (or its numpy)
        )
        h.mode = mavutil.mode_string_v10(m)

    def _sys_status(self, m: Any) -> None:
        h = self._heard
        h.sensors_present = m.onboard_control_sensors_present
        h.sensors_enabled = m.onboard_control_sensors_enabled
        h.sensors_health = m.onboard_control_sensors_health
        # UINT16_MAX / -1 mean "not known" (SYS_STATUS field docs).
        if m.voltage_battery != 65535:
            h.battery_voltage_v = m.voltage_battery / 1000.0
        if m.current_battery != -1:
            h.battery_current_a = m.current_battery / 100.0
        if m.battery_remaining != -1:
            h.battery_remaining_pct = float(m.battery_remaining)

    def _battery_status(self, m: Any) -> None:
        if m.id != 0:
            return
        h = self._heard
        if m.battery_remaining != -1:
            h.battery_remaining_pct = float(m.battery_remaining)
        if m.current_battery != -1:
            h.battery_current_a = m.current_battery / 100.0

    def take_reboot(self) -> bool:
        """Whether the autopilot has rebooted since the last call (its time since boot went back)."""
        with self._lock:
            rebooted, self._rebooted = self._rebooted, False
        return rebooted

    def _boot_time(self, boot_ms: int) -> None:
        last, self._boot_ms = self._boot_ms, boot_ms
        h = self._heard
        h.autopilot_time_s = boot_ms / 1000.0
        # Back by more than a jitter, and not uint32 milliseconds wrapping after 49 days.
        if last is None or boot_ms + REBOOT_BACK_MS >= last or last > 0xFFFFFFFF - 3_600_000:
            return
        # A fresh autopilot: its home, landed state, EKF and mission item are to be heard again.
        h.home_lat_deg = h.home_lon_deg = h.home_alt_msl_m = None
        h.landed_state = h.ekf_flags = h.mission_current_seq = h.mission_state = None
        h.autopilot_reboots += 1
        self._rebooted = True

    def _global_position_int(self, m: Any) -> None:
        h = self._heard
        self._boot_time(m.time_boot_ms)
        if m.lat == 0 and m.lon == 0:
            return  # ArduPilot before its EKF origin: not a position (a take-off point 6,000 km away)
        h.lat_deg = m.lat / 1e7
        h.lon_deg = m.lon / 1e7
        h.alt_msl_m = m.alt / 1000.0
        h.alt_rel_m = m.relative_alt / 1000.0
        h.position_time = self._clock()

    def _gps_raw_int(self, m: Any) -> None:
        self._heard.gps_fix_type = m.fix_type
        self._heard.satellites_visible = None if m.satellites_visible == 255 else m.satellites_visible

    def _home_position(self, m: Any) -> None:
        if m.latitude == 0 and m.longitude == 0:
            return  # an autopilot without a home yet; 0/0 is no home to fly back to or measure from
        h = self._heard
        h.home_lat_deg, h.home_lon_deg, h.home_alt_msl_m = m.latitude / 1e7, m.longitude / 1e7, m.altitude / 1000.0

    def _extended_sys_state(self, m: Any) -> None:
        self._heard.landed_state = m.landed_state

    def _ekf_status_report(self, m: Any) -> None:
        self._heard.ekf_flags = m.flags

    def _mission_current(self, m: Any) -> None:
        # UINT16_MAX is no item. PX4 1.17 SITL sent it right after MISSION_START (in one run of three, and in two
        # CI runs); taken as a seq it put every PoI behind the vehicle before take-off: "completed" on the ground.
        h = self._heard
        if m.seq != NO_MISSION_ITEM:
            h.mission_current_seq = m.seq
        # MISSION_CURRENT.total (extension): PX4 sends UINT16_MAX with no mission; ArduCopter 4.1 leaves the
        # extension off, which reads 0 (as no total).
        total = getattr(m, "total", 0)
        if total:
            h.mission_total = 0 if total == NO_MISSION_ITEM else total
        h.mission_current_time = self._clock()
        # MISSION_CURRENT.mission_state (MAVLink 2 extension; PX4 sends it, ArduPilot 4.1 does not): 0 unknown.
        h.mission_state = getattr(m, "mission_state", 0) or None

    def _mission_item_reached(self, m: Any) -> None:
        if m.seq in self._stale and self._clock() < self._stale_until:
            return
        if m.seq not in self._reached_set:
            self._reached_set.add(m.seq)
            self._reached.append(m.seq)

    def _command_ack(self, m: Any) -> None:
        self._heard.last_command_ack = (m.command, m.result)

    def _mission_ack(self, m: Any) -> None:
        h = self._heard
        mission_type = getattr(m, "mission_type", 0)
        h.last_mission_ack = (m.type, mission_type)
        # ArduPilot answers an item out of order with INVALID_SEQUENCE and keeps the upload open: a refusal
        # then an ACCEPTED is accepted.
        if mission_type == mavlink.MAV_MISSION_TYPE_MISSION and (self._own_upload_open or
                                                                 h.own_upload_refused):
            # The end of our upload (the link passes only MISSION_ACKs addressed to us): what MISSION_CURRENT
            # says from here on is of the mission it left on board.
            self._own_upload_open = False
            self._own_upload_acked = self._clock()
            h.own_upload_refused = m.type != mavlink.MAV_MISSION_ACCEPTED
            if m.type == mavlink.MAV_MISSION_ACCEPTED:
                h.own_mission_count = self._own_upload_count
            h.own_mission_write_time = self._own_upload_acked

    def _plan_received(self) -> None:
        """ArduPilot's "Flight plan received": one per upload of ours, while it is open or just acked (it comes
        right before the MISSION_ACK, measured on ArduCopter 4.1 SITL); any other is another station's."""
        acked = self._own_upload_acked
        if self._own_plan_pending and (self._own_upload_open or
                                       (acked is not None and self._clock() - acked < OWN_PLAN_S)):
            self._own_plan_pending = False
            return
        self._heard.foreign_plans += 1

    def _statustext(self, m: Any) -> None:
        """One line per STATUSTEXT, or per message a sender split into chunks.

        A text longer than 50 characters comes in chunks with the same ``id``
        and rising ``chunk_seq``; every chunk but the last is full (PX4 sends
        "Arming denied: Resolve system health failures firs" + "t").
        """
        text = m.text
        if isinstance(text, bytes):
            text = text.decode("utf-8", "replace")
        text = text.rstrip("\x00")
        text_id = getattr(m, "id", 0)
        if text_id:
            parts = self._chunks.setdefault(text_id, {})
            parts[getattr(m, "chunk_seq", 0)] = text
            if len(text) >= STATUSTEXT_CHUNK:
                while len(self._chunks) > STATUSTEXT_IDS_KEPT:  # chunks whose end never came
                    self._chunks.pop(next(iter(self._chunks)))
                return
            text = "".join(parts[k] for k in sorted(parts))
            del self._chunks[text_id]
        self._texts.append(text)
        del self._texts[:-STATUSTEXT_KEPT]
        if text == PLAN_RECEIVED:
            self._plan_received()


_HANDLERS = {
    "HEARTBEAT": TelemetryStore._heartbeat,
    "SYS_STATUS": TelemetryStore._sys_status,
    "BATTERY_STATUS": TelemetryStore._battery_status,
    "GLOBAL_POSITION_INT": TelemetryStore._global_position_int,
    "GPS_RAW_INT": TelemetryStore._gps_raw_int,
    "HOME_POSITION": TelemetryStore._home_position,
    "EXTENDED_SYS_STATE": TelemetryStore._extended_sys_state,
    "EKF_STATUS_REPORT": TelemetryStore._ekf_status_report,
    "MISSION_CURRENT": TelemetryStore._mission_current,
    "MISSION_ITEM_REACHED": TelemetryStore._mission_item_reached,
    "COMMAND_ACK": TelemetryStore._command_ack,
    "MISSION_ACK": TelemetryStore._mission_ack,
    "STATUSTEXT": TelemetryStore._statustext,
}
