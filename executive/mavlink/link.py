"""The MAVLink link to one autopilot.

One reader thread owns the port: it parses every incoming byte with pymavlink,
finds the autopilot by its HEARTBEAT, folds that system's messages (and no
other system's) into the :class:`~executive.mavlink.telemetry.TelemetryStore`, sends
our own HEARTBEAT at 1 Hz, asks for the telemetry streams, and drives the
protocol handlers (commands, mission transfers) the moment a reply arrives.
Every write goes through one lock.
"""

from __future__ import annotations

import logging
import threading
import time
from collections.abc import Callable
from typing import Any

from executive.mavlink import signing
from executive.mavlink.endpoint import ProtocolHandler
from executive.mavlink.link_config import LinkConfig
from executive.mavlink.link_state import LinkChange
from executive.mavlink.mavutil_v2 import mavutil
from executive.mavlink.mission_transfer import TransferQueue
from executive.mavlink.names import enum_name
from executive.mavlink.streams import StreamRequests
from executive.mavlink.telemetry import TelemetryStore
from executive.mavlink.tlog import TelemetryLog
from executive.schema.clock import monotonic

mavlink = mavutil.mavlink
log = logging.getLogger("bt_exec.link")

# Vehicle kinds whose HEARTBEAT is not an autopilot's, even with an autopilot field set.
_NOT_AUTOPILOT_TYPES = {mavlink.MAV_TYPE_GCS, mavlink.MAV_TYPE_ONBOARD_CONTROLLER, mavlink.MAV_TYPE_GIMBAL,
                        mavlink.MAV_TYPE_CAMERA, mavlink.MAV_TYPE_ADSB, mavlink.MAV_TYPE_ANTENNA_TRACKER}

# Heartbeat, link check, stream requests and protocol timeouts run this often, not per message; more often
# while a mission transfer runs (its item timeout is 250 ms).
TIMER_PERIOD_S = 0.02
TRANSFER_TIMER_PERIOD_S = 0.005
# A transfer that has heard nothing this long is waiting out a timeout (a lost message): select() again.
POLL_QUIET_S = 0.05


class LinkError(Exception):
    """The port could not be opened, or no autopilot answered (``bad_frames``: what was heard instead)."""

    def __init__(self, message: str, bad_frames: int = 0) -> None:
        super().__init__(message)
        self.bad_frames = bad_frames


class MavlinkLink:
    """pymavlink connection + reader thread + heartbeat + stream requests."""

    def __init__(self, config: LinkConfig, store: TelemetryStore | None = None):
        self.config = config
        self.store = store or TelemetryStore(link_timeout_s=config.link_timeout_s)
        self._send_lock = threading.Lock()
        self._handlers_lock = threading.Lock()
        self._handlers: list[ProtocolHandler] = []
        self._stop = threading.Event()
        self._closed = False
        self._thread: threading.Thread | None = None
        self._next_pumped_timers = 0.0
        self._conn: Any = None  # pymavlink's connection (no type information)
        self.target_system: int | None = None
        self.target_component: int | None = None
        self.mav_autopilot: int | None = None  # HEARTBEAT.autopilot of the autopilot found (MAV_AUTOPILOT)
        self.vehicle_type: int | None = None  # HEARTBEAT.type of the autopilot
        self.discovered = threading.Event()
        self._next_heartbeat = 0.0
        self._others: set[int] = set()  # other autopilots' sysids heard, each warned about once
        self.streams = StreamRequests()
        self.messages_in = 0
        self.messages_out = 0
        self.on_protocol_event: Callable[[], None] | None = None
        self.transfers = TransferQueue()
        self._streams_wanted = config.streams
        self.tlog: TelemetryLog | None = None
        self.internal_errors = 0  # exceptions the reader caught in its own code (each a bug)
        self._errors_logged: set[str] = set()

    # -- life cycle --------------------------------------------------------
    def open(self, reader: bool = True, port: Callable[[int, int], Any] | None = None) -> None:
        """Open the port and start the reader thread (without ``reader``, the caller reads with :meth:`pump`).
        ``port`` makes the pymavlink connection (given the source system and component) instead of the URL:
        the stepped clock's, in this process."""
        url = self.config.url
        try:
            self._conn = port(self.config.source_system, self.config.source_component) if port is not None \
                else mavutil.mavlink_connection(
                    url, baud=self.config.baud, source_system=self.config.source_system,
                    source_component=self.config.source_component, dialect="ardupilotmega",
                    autoreconnect=url.startswith("tcp:"))
        except Exception as exc:  # pymavlink raises OSError, SerialException, ...
            raise LinkError(f"cannot open {url}: {exc}") from exc
        # Speak MAVLink 2 from the first byte; pymavlink otherwise starts in 1.
        self._conn.WIRE_PROTOCOL_VERSION = "2.0"
        self._conn.mav.WIRE_PROTOCOL_VERSION = "2.0"
        if self.config.signing_key is not None:
            signing.enable(self._conn.mav, self.config.signing_key)
        if self.config.tlog:
            self.tlog = TelemetryLog(self.config.tlog, durable=reader)  # no reader: the stepped clock's flight
        if reader:
            self._thread = threading.Thread(target=self._run, name="mavlink-reader", daemon=True)
            self._thread.start()

    def wait_autopilot(self, timeout_s: float) -> bool:
        return self.discovered.wait(timeout_s)

    def close(self) -> None:
        """Stop reading and close the port (once: a second call does nothing)."""
        if self._closed:
            return
        self._closed = True
        self._stop.set()
        if self._thread is not None:
            self._thread.join(timeout=2.0)
            log.info("link closed: %d messages from the autopilot, %d sent, %d bad frames", self.messages_in,
                     self.messages_out, self.bad_frames)
            if self.config.signing_key is not None:
                log.info("signing: %s", self.signing_counts())
        if self._conn is not None:
            try:
                self._conn.close()
            except Exception:  # closing a dead port must not mask the real outcome
                pass
        if self.tlog is not None:
            self.tlog.close()

    def set_signing(self, key: bytes | None) -> None:
        """Start (or, with None, stop) signing on an open link: from the next message, both ways."""
        with self._send_lock:
            self.config.signing_key = key
            if key is None:
                signing.disable(self._conn.mav)
            else:
                signing.enable(self._conn.mav, key)

    @property
    def bad_frames(self) -> int:
        """Frames pymavlink could not take: bad CRC, bad length, garbage before a start byte (not signing's)."""
        if self._conn is None:
            return 0
        mav = self._conn.mav
        # pymavlink counts a message signing refused among its receive errors too (reject_count, kept
        # when signing is turned off again).
        return max(0, int(mav.total_receive_errors) - int(mav.signing.reject_count))

    def signing_counts(self) -> signing.SigningCounts | None:
        """What signing verified and dropped so far; None without a key."""
        if self.config.signing_key is None or self._conn is None:
            return None
        return signing.SigningCounts.of(self._conn.mav)

    @property
    def mav(self) -> Any:
        """pymavlink's encoder, for building messages (``link.mav.command_long_encode``)."""
        return self._conn.mav

    # -- writes ----------------------------------------------------------------
    def send(self, msg: Any) -> None:
        with self._send_lock:
            try:
                self._conn.mav.send(msg)
            except OSError as exc:
                # A UDP peer that went away, a serial adapter unplugged: the
                # autopilot's own failsafe is in charge; we keep the port.
                log.debug("send %s failed: %s", msg.get_type(), exc)
                return
            self.messages_out += 1
            if self.tlog is not None:
                self.tlog.write(msg.get_msgbuf())

    def addressed_to_us(self, msg: Any) -> bool:
        """A reply meant for us, not for another GCS on the same link (targets 0 mean broadcast)."""
        ts = getattr(msg, "target_system", 0)
        tc = getattr(msg, "target_component", 0)
        return ts in (0, self.config.source_system) and tc in (0, self.config.source_component)

    def notify(self) -> None:
        """A protocol exchange finished: wake the tree so it reacts now, not next tick."""
        if self.on_protocol_event is not None:
            self.on_protocol_event()

    def request_streams(self) -> None:
        """Start asking for the telemetry streams (SET_MESSAGE_INTERVAL), if not already."""
        self._streams_wanted = True

    def add_handler(self, handler: ProtocolHandler) -> None:
        with self._handlers_lock:
            self._handlers.append(handler)

    # -- reader thread -----------------------------------------------------
    def _run(self) -> None:
        next_timers = 0.0
        last_message = 0.0
        while not self._stop.is_set():
            # While a mission transfer runs, poll the port instead of sleeping in select(): waking a
            # sleeping thread costs ~0.1 ms, and ArduPilot takes the next item in the same loop only if
            # it is back that fast (bench/upload.py). It spins one core while the transfer is answered,
            # not while it waits out a timeout for a lost message (POLL_QUIET_S).
            polling = self.config.poll_transfers and self.transfers.under_way \
                and monotonic() - last_message < POLL_QUIET_S
            try:
                msg = self._conn.recv_msg() if polling else self._conn.recv_match(blocking=True, timeout=0.02)
            except (OSError, ValueError) as exc:
                log.debug("read failed: %s", exc)
                time.sleep(0.05)
                msg = None
            now = monotonic()
            if msg is not None:
                last_message = now
                self._take(msg, now)
            # A HEARTBEAT may bring the link up: ask for the streams before reading on (a message seen
            # before the request counts as flowing, and is not asked for).
            if now >= next_timers or (msg is not None and msg.get_type() == "HEARTBEAT"):
                self._run_timers(now)
                next_timers = now + (TRANSFER_TIMER_PERIOD_S if polling else TIMER_PERIOD_S)

    def pump(self) -> None:
        """On the stepped clock (opened with ``reader=False``): take every message waiting, then run the timers
        that are due, without blocking. The flight's one thread calls it after each step of the simulator."""
        now = monotonic()
        while True:
            try:
                msg = self._conn.recv_msg()
            except (OSError, ValueError) as exc:
                log.debug("read failed: %s", exc)
                msg = None
            if msg is None:
                break
            self._take(msg, now)
            if msg.get_type() == "HEARTBEAT":
                self._run_timers(now)
                self._next_pumped_timers = now + TIMER_PERIOD_S
        if now >= self._next_pumped_timers:
            self._run_timers(now)
            self._next_pumped_timers = now + (TRANSFER_TIMER_PERIOD_S if self.transfers.under_way
                                              else TIMER_PERIOD_S)

    def _take(self, msg: Any, now: float) -> None:
        try:
            if self.tlog is not None and msg.get_type() != "BAD_DATA":
                self.tlog.write(msg.get_msgbuf())
            self._dispatch(msg, now)
        except Exception:  # the reader must outlive any message: it is the executive's only ears
            self._internal_error("reading", msg)

    def _run_timers(self, now: float) -> None:
        try:
            self._timers(now)
        except Exception:
            self._internal_error("running the link's timers", None)

    def _internal_error(self, doing: str, msg: Any) -> None:
        """A bug in the link's own code: logged once per kind of message, and the reader reads on."""
        what = msg.get_type() if msg is not None else "timer"
        self.internal_errors += 1
        if what in self._errors_logged:
            return
        self._errors_logged.add(what)
        log.exception("internal error %s %s (the link reads on; further errors on %s are counted, not logged)",
                      doing, _describe(msg), what)

    def _run_handler(self, handler: ProtocolHandler, msg: Any, now: float) -> None:
        """``handler.on_message(msg)`` (or ``on_timer`` without msg); if it raises, that exchange alone ends."""
        try:
            if msg is None:
                handler.on_timer(now)
            else:
                handler.on_message(msg, now)
            return
        except Exception as exc:
            self.internal_errors += 1
            log.exception("internal error in %s on %s: that exchange is ended, the link reads on",
                          type(handler).__name__, _describe(msg) if msg is not None else "its timer")
            reason = f"internal error on {msg.get_type() if msg is not None else 'a timer'}: " \
                     f"{type(exc).__name__}: {exc}"
        try:
            handler.abort(reason, now)
        except Exception:
            log.exception("internal error ending %s: dropped", type(handler).__name__)
            handler.finished = True
            self.notify()

    def _is_autopilot_heartbeat(self, msg: Any) -> bool:
        want = self.config.target_system
        return self._is_autopilot_heartbeat_of_any(msg) and (want is None or msg.get_srcSystem() == want)

    @staticmethod
    def _is_autopilot_heartbeat_of_any(msg: Any) -> bool:
        return msg.autopilot != mavlink.MAV_AUTOPILOT_INVALID and msg.type not in _NOT_AUTOPILOT_TYPES

    def _dispatch(self, msg: Any, now: float) -> None:
        kind = msg.get_type()
        if kind == "BAD_DATA":
            self.store.note_bad_frames(self.bad_frames)
            return
        src_sys, src_comp = msg.get_srcSystem(), msg.get_srcComponent()
        if self.target_system is None:
            if kind == "HEARTBEAT" and self._is_autopilot_heartbeat(msg):
                self._discover(msg, now)
            else:
                return
        if src_sys != self.target_system or src_comp != self.target_component:
            if kind == "HEARTBEAT" and src_sys != self.target_system and src_sys not in self._others \
                    and self._is_autopilot_heartbeat_of_any(msg):
                self._others.add(src_sys)
                log.warning("another autopilot on the link, sysid %d: ignored (flying sysid %d; "
                            "connection.target_system picks one)", src_sys, self.target_system)
            return
        self.messages_in += 1
        discovering = not self.discovered.is_set()
        self.streams.seen(msg.get_msgId(), now)
        self.store.update(msg)
        if kind == "HEARTBEAT":
            self._follow(self.store.take_link_changes(), now)
        if kind == "GLOBAL_POSITION_INT" and self.store.take_reboot():
            log.warning("the autopilot rebooted (its time since boot went back to %.1f s): asking for telemetry "
                        "again; its battery monitor counts from its boot", msg.time_boot_ms / 1000.0)
            self.streams.forget()
            self.streams.ask_at(now)
        if discovering:
            # Only now: the first snapshot anyone takes after wait_autopilot() has this heartbeat
            # (link up), never a link "lost" before the first HEARTBEAT was folded in.
            self.discovered.set()
        if not self._handlers:  # most messages, most of the time: no exchange under way
            return
        with self._handlers_lock:
            handlers = list(self._handlers)
        for h in handlers:
            self._run_handler(h, msg, now)

    def _discover(self, msg: Any, now: float) -> None:
        self.target_system = msg.get_srcSystem()
        self.target_component = msg.get_srcComponent()
        self.mav_autopilot = msg.autopilot
        self.vehicle_type = msg.type
        self.store.set_identity(self.target_system, self.target_component, msg.autopilot, msg.type)
        log.info("autopilot found: sysid %d compid %d (%s)", self.target_system,
                 self.target_component, enum_name("MAV_AUTOPILOT", msg.autopilot))
        buf = msg.get_msgbuf()
        if self.config.signing_key is None and buf[0] == mavlink.PROTOCOL_MARKER_V2 \
                and buf[2] & mavlink.MAVLINK_IFLAG_SIGNED:
            log.warning("the autopilot signs its messages and this link has no key: it may drop everything "
                        "sent (give its key with --signing-key)")

    def _timers(self, now: float) -> None:
        if now >= self._next_heartbeat:
            self._next_heartbeat = now + 1.0
            self.send(self.mav.heartbeat_encode(
                mavlink.MAV_TYPE_ONBOARD_CONTROLLER, mavlink.MAV_AUTOPILOT_INVALID, 0, 0,
                mavlink.MAV_STATE_ACTIVE))
        self._follow(self.store.check_link(), now)
        if self._streams_wanted and self.target_system is not None and self.store.link_up:
            self.streams.request(self, now)
        if not self._handlers:  # no exchange under way: most of the time
            return
        with self._handlers_lock:
            handlers = list(self._handlers)
        for h in handlers:
            self._run_handler(h, None, now)
        with self._handlers_lock:
            self._handlers = [h for h in self._handlers if not h.finished]


    def _follow(self, changes: list[LinkChange], now: float) -> None:
        """Act on the link's changes (the store's :class:`~executive.mavlink.link_state.LinkState` says them)."""
        for change in changes:
            if change is LinkChange.LOST:
                self.streams.forget()
                log.warning("autopilot heartbeat lost")
                continue
            if change is LinkChange.BACK:
                log.info("autopilot heartbeat back: asking for telemetry again")
            self.streams.ask_at(now)


def _describe(msg: Any) -> str:
    """A message as the log shows it: its fields, or its bytes where it cannot say them."""
    try:
        return str(msg)
    except Exception:
        return f"{msg.get_type()} {bytes(msg.get_msgbuf()).hex()}"
