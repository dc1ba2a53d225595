"""Telemetry of the one autopilot the executive flies.

The link's reader thread feeds :class:`TelemetryStore` with every message from
the autopilot; the runner copies a :class:`Snapshot` out of it before each tick,
so every behaviour in a tick sees the same, consistent picture.
"""

from __future__ import annotations

import math
import threading
from typing import Any, Callable

from pymavlink.dialects.v20 import ardupilotmega as mavlink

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
    "link_ok",
    "gps_fix_type",
)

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
        self._values: dict[str, Any] = {}
        self._reached: list[int] = []
        self._reached_set: set[int] = set()
        self._stale: set[int] = set()  # reached in the mission replaced, while PX4 may still be resending them
        self._stale_until = 0.0
        self._texts: list[str] = []
        self._chunks: dict[int, dict[int, str]] = {}  # STATUSTEXT id -> chunk_seq -> text
        self._last_heartbeat: float | None = None
        self._link_timeout_s = link_timeout_s
        self._link_was_ok = False
        self._outages = 0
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
            self._values["bad_frames"] = count

    def set_identity(self, sysid: int, compid: int, autopilot: int, vehicle_type: int) -> None:
        with self._lock:
            self._values.update(target_system=sysid, target_component=compid,
                                mav_autopilot=autopilot, vehicle_type=vehicle_type)

    def update(self, msg: Any) -> None:
        """Fold one message from the autopilot into the store."""
        kind = msg.get_type()
        handler = _HANDLERS.get(kind)
        if handler is None:
            return
        with self._lock:
            get = self._values.get
            before = tuple(map(get, SAFETY_FIELDS))
            was_ok = self._link_was_ok
            handler(self, msg)
            now_ok = self._link_was_ok
            after = tuple(map(get, SAFETY_FIELDS))
        if (before != after or was_ok != now_ok) and self.on_safety_change:
            self.on_safety_change()

    def check_link(self) -> bool:
        """Called periodically by the reader thread: notices heartbeat loss.

        Returns whether the link is up."""
        with self._lock:
            lost = self._notice_loss()
            ok = self._link_was_ok
        if lost and self.on_safety_change:
            self.on_safety_change()
        return ok

    def note_own_mission_write(self, upload: int | None = None) -> None:
        """The executive writes the mission on board: an upload (``upload``) of its own starts, or it sends the
        vehicle to an item (MISSION_SET_CURRENT, MISSION_START, the mission's mode). What the autopilot says of
        the mission next is ours. ``upload`` is the upload's item count."""
        with self._lock:
            v = self._values
            v["own_mission_writes"] = v.get("own_mission_writes", 0) + 1
            v["own_mission_write_time"] = self._clock()
            if upload is not None:
                self._own_upload_open = self._own_plan_pending = True
                self._own_upload_count = upload
                v["own_upload_refused"] = False

    def forget_mission_progress(self) -> None:
        """A new mission was uploaded: reached items of the old one no longer count."""
        with self._lock:
            # PX4 sends each reached seq about 10 times, ~1 s apart (../shared/px4-sitl/README.md): those of the
            # mission replaced are not the new one's. A new item of the same seq reached in that time is
            # counted when MISSION_CURRENT goes past it.
            if link_quirks(self._values.get("mav_autopilot")).resends_reached and self._reached:
                self._stale = {self._reached[-1]}  # the one it resends (ArduPilot sends each once)
                self._stale_until = self._clock() + STALE_REACHED_S
            self._reached.clear()
            self._reached_set.clear()
            self._values.pop("mission_current_seq", None)

    def _notice_loss(self) -> bool:
        """With the lock held: the heartbeat is overdue, so the link is lost (and counted) now.

        Both the reader thread's periodic check and a snapshot call this, so an
        outage the tree saw is always counted, however short."""
        if self._link_was_ok and self._age() > self._link_timeout_s:
            self._link_was_ok = False
            self._outages += 1
            return True
        return False

    def _age(self) -> float:
        if self._last_heartbeat is None:
            return math.inf
        return self._clock() - self._last_heartbeat

    # -- reads (runner) ------------------------------------------------------
    def snapshot(self) -> Snapshot:
        with self._lock:
            self._notice_loss()
            age = self._age()
            values = dict(self._values)
            values.update(
                time=self._clock(),
                heartbeat_age_s=age,
                link_ok=self._link_was_ok,
                link_outages=self._outages,
                mission_reached=tuple(self._reached),
                statustext=tuple(self._texts),
            )
            if self._own_upload_open and self._clock() - values.get("own_mission_write_time", 0.0) \
                    >= OWN_UPLOAD_OPEN_S:  # never acked: over, and what it left on board is not known
                values["own_upload_refused"] = True
            else:
                values["own_upload_open"] = self._own_upload_open
        return Snapshot.of(values)

    # -- per-message folding (called with the lock held) ----------------------
    def _heartbeat(self, m: Any) -> None:
        v = self._values
        self._last_heartbeat = self._clock()
        self._link_was_ok = True
        v["heartbeats"] = v.get("heartbeats", 0) + 1
        v["system_status"] = m.system_status
        v["base_mode"] = m.base_mode
        v["custom_mode"] = m.custom_mode
        v["armed"] = bool(m.base_mode & mavlink.MAV_MODE_FLAG_SAFETY_ARMED)
        from executive.mavlink.mavutil_v2 import (
            mavutil,  # loaded by the link already; `check` never needs it (or its numpy)
        )
        v["mode"] = mavutil.mode_string_v10(m)

    def _sys_status(self, m: Any) -> None:
        v = self._values
        v["sensors_present"] = m.onboard_control_sensors_present
        v["sensors_enabled"] = m.onboard_control_sensors_enabled
        v["sensors_health"] = m.onboard_control_sensors_health
        # UINT16_MAX / -1 mean "not known" (SYS_STATUS field docs).
        if m.voltage_battery != 65535:
            v["battery_voltage_v"] = m.voltage_battery / 1000.0
        if m.current_battery != -1:
            v["battery_current_a"] = m.current_battery / 100.0
        if m.battery_remaining != -1:
            v["battery_remaining_pct"] = float(m.battery_remaining)

    def _battery_status(self, m: Any) -> None:
        if m.id != 0:
            return
        v = self._values
        if m.battery_remaining != -1:
            v["battery_remaining_pct"] = float(m.battery_remaining)
        if m.current_battery != -1:
            v["battery_current_a"] = m.current_battery / 100.0

    def take_reboot(self) -> bool:
        """Whether the autopilot has rebooted since the last call (its time since boot went back)."""
        with self._lock:
            rebooted, self._rebooted = self._rebooted, False
        return rebooted

    def _boot_time(self, boot_ms: int) -> None:
        last, self._boot_ms = self._boot_ms, boot_ms
        self._values["autopilot_time_s"] = boot_ms / 1000.0
        # Back by more than a jitter, and not uint32 milliseconds wrapping after 49 days.
        if last is None or boot_ms + REBOOT_BACK_MS >= last or last > 0xFFFFFFFF - 3_600_000:
            return
        # A fresh autopilot: its home, landed state, EKF and mission item are to be heard again.
        for name in ("home_lat_deg", "home_lon_deg", "home_alt_msl_m", "landed_state", "ekf_flags",
                     "mission_current_seq", "mission_state"):
            self._values.pop(name, None)
        self._values["autopilot_reboots"] = self._values.get("autopilot_reboots", 0) + 1
        self._rebooted = True

    def _global_position_int(self, m: Any) -> None:
        v = self._values
        self._boot_time(m.time_boot_ms)
        if m.lat == 0 and m.lon == 0:
            return  # ArduPilot before its EKF origin: not a position (a take-off point 6,000 km away)
        v["lat_deg"] = m.lat / 1e7
        v["lon_deg"] = m.lon / 1e7
        v["alt_msl_m"] = m.alt / 1000.0
        v["alt_rel_m"] = m.relative_alt / 1000.0
        v["position_time"] = self._clock()

    def _gps_raw_int(self, m: Any) -> None:
        self._values["gps_fix_type"] = m.fix_type
        self._values["satellites_visible"] = None if m.satellites_visible == 255 else m.satellites_visible

    def _home_position(self, m: Any) -> None:
        if m.latitude == 0 and m.longitude == 0:
            return  # an autopilot without a home yet; 0/0 is no home to fly back to or measure from
        self._values.update(home_lat_deg=m.latitude / 1e7, home_lon_deg=m.longitude / 1e7,
                            home_alt_msl_m=m.altitude / 1000.0)

    def _extended_sys_state(self, m: Any) -> None:
        self._values["landed_state"] = m.landed_state

    def _ekf_status_report(self, m: Any) -> None:
        self._values["ekf_flags"] = m.flags

    def _mission_current(self, m: Any) -> None:
        # UINT16_MAX is no item. PX4 1.17 SITL sent it right after MISSION_START (in one run of three, and in two
        # CI runs); taken as a seq it put every PoI behind the vehicle before take-off: "completed" on the ground.
        if m.seq != NO_MISSION_ITEM:
            self._values["mission_current_seq"] = m.seq
        # MISSION_CURRENT.total (extension): PX4 sends UINT16_MAX with no mission; ArduCopter 4.1 leaves the
        # extension off, which reads 0 (as no total).
        total = getattr(m, "total", 0)
        if total:
            self._values["mission_total"] = 0 if total == NO_MISSION_ITEM else total
        self._values["mission_current_time"] = self._clock()
        # MISSION_CURRENT.mission_state (MAVLink 2 extension; PX4 sends it, ArduPilot 4.1 does not): 0 unknown.
        self._values["mission_state"] = getattr(m, "mission_state", 0) or None

    def _mission_item_reached(self, m: Any) -> None:
        if m.seq in self._stale and self._clock() < self._stale_until:
            return
        if m.seq not in self._reached_set:
            self._reached_set.add(m.seq)
            self._reached.append(m.seq)

    def _command_ack(self, m: Any) -> None:
        self._values["last_command_ack"] = (m.command, m.result)

    def _mission_ack(self, m: Any) -> None:
        mission_type = getattr(m, "mission_type", 0)
        self._values["last_mission_ack"] = (m.type, mission_type)
        # ArduPilot answers an item out of order with INVALID_SEQUENCE and keeps the upload open: a refusal
        # then an ACCEPTED is accepted.
        if mission_type == mavlink.MAV_MISSION_TYPE_MISSION and (self._own_upload_open or
                                                                 self._values.get("own_upload_refused")):
            # The end of our upload (the link passes only MISSION_ACKs addressed to us): what MISSION_CURRENT
            # says from here on is of the mission it left on board.
            self._own_upload_open = False
            self._own_upload_acked = self._clock()
            self._values["own_upload_refused"] = m.type != mavlink.MAV_MISSION_ACCEPTED
            if m.type == mavlink.MAV_MISSION_ACCEPTED:
                self._values["own_mission_count"] = self._own_upload_count
            self._values["own_mission_write_time"] = self._own_upload_acked

    def _plan_received(self) -> None:
        """ArduPilot's "Flight plan received": one per upload of ours, while it is open or just acked (it comes
        right before the MISSION_ACK, measured on ArduCopter 4.1 SITL); any other is another station's."""
        acked = self._own_upload_acked
        if self._own_plan_pending and (self._own_upload_open or
                                       (acked is not None and self._clock() - acked < OWN_PLAN_S)):
            self._own_plan_pending = False
            return
        self._values["foreign_plans"] = self._values.get("foreign_plans", 0) + 1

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
