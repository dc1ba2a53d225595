"""One flight: a loaded mission and its options wired into the link, the telemetry store, the vehicle, the tree,
the runner and the onboard API, flown to its end.

This is the only place that assembles a flight: ``bt-exec run`` (executive.cli.run) and a campaign's flights
(executive.campaign.flight) fly through it. What it cannot fly (a log that cannot be written, no connection, the
wrong autopilot) is :class:`FlightError`, said before anything is sent to the vehicle.
"""

from __future__ import annotations

import dataclasses
import logging
import signal
import sys
import threading
from collections.abc import Callable
from dataclasses import dataclass
from types import FrameType
from typing import TYPE_CHECKING, Any, Protocol, TextIO

from executive.flight.connect import open_link, wrong_autopilot
from executive.flight.context import flight_context
from executive.flight.files import flight_log_path
from executive.flight.mission_file import Mission
from executive.flight.options import FlightOptions
from executive.mavlink.link_config import LinkConfig
from executive.schema.clock import monotonic
from executive.tree import blackboard
from executive.tree.blackboard import MissionContext
from executive.tree.flight_log import JsonLinesLog
from executive.tree.outcome import EXIT_BAD_INPUT, Outcome
from executive.tree.run_result import LinkTally, RunResult
from executive.tree.runner import Aircraft, OnStop, Runner
from executive.tree.ticks import TickTiming
from executive.vehicle.mavlink_vehicle import Vehicle

if TYPE_CHECKING:
    from executive.api.server import ApiServer
    from executive.api.state import FlightState
    from executive.mavlink.link import MavlinkLink
    from executive.tree.requests import RequestInbox

log = logging.getLogger("bt_exec")


class Stepping(Protocol):
    """A simulated autopilot on a stepped clock in this process (executive.campaign.stepped.SteppedFlight): the
    link is pumped by its steps, and the runner's waits are made of them."""

    on_limit: Callable[[str], None] | None

    def port(self, source_system: int, source_component: int) -> Any: ...
    def attach(self, link: Any) -> None: ...
    def until(self, done: Callable[[], bool], timeout_s: float) -> bool: ...
    def wait(self, event: threading.Event, timeout_s: float) -> bool: ...


class FlightError(Exception):
    """What stops a flight before anything is sent to the vehicle: said as ``bt-exec: MESSAGE``, exit 2."""

    exit_code = EXIT_BAD_INPUT


@dataclass(frozen=True)
class FlightEnd:
    """How the flight ended: its result, and the one line said of it."""

    result: RunResult
    line: str

    @property
    def exit_code(self) -> int:
        return self.result.exit_code


def tree_diagram(mission: Mission) -> Any:
    """The mission's tree as ``bt-exec render`` draws it (its dot text and node ids), for the live view and the
    flight log's header (``bt-exec view``); dot itself runs only when a viewer asks."""
    from executive.review.render import diagram
    from executive.tree.loader.build import resolved
    root = resolved(mission.tree, mission.parameters, mission.registry)
    return diagram(root, mission.registry, f"{mission.name} ({mission.path.name})", str(mission.tree.path))


def nothing_left(context: MissionContext, resume: str | None) -> FlightEnd | None:
    """A flight resumed (``resume``: its log) whose log reached every PoI: its end, with nothing flown; else
    None."""
    if context.document is None or context.document.pois or not resume:
        return None
    result = RunResult(Outcome.COMPLETED, f"every PoI was reached by the flight of {resume}: nothing left to fly",
                       pois_done=context.done_before, resumed_from=context.resumed_from)
    return FlightEnd(result, result.line())


def on_flight_clock(result: RunResult, speedup: float) -> RunResult:
    """The summary's durations in the flight's own seconds: the built-in simulator's clock runs ``speedup`` times
    the machine's from the first message it hears (executive.sim.autopilot), the runner's is the machine's."""
    return dataclasses.replace(result, duration_s=result.duration_s * speedup,
                               upload_s=None if result.upload_s is None else result.upload_s * speedup)


class Flight:
    """``mission`` flown with ``options``; on ``stepped`` (a simulator on the stepped clock), or on the machine's
    clock against the connection the options or the mission name.

    Made, it has read what the mission flies (:attr:`context`, unless given: raises Problems for a ``resume`` log
    that is no flight of it); :meth:`fly` connects and flies, or flies over a link already open (several flights
    in turn on one link: each a new Flight, the link the caller's).
    """

    def __init__(self, mission: Mission, options: FlightOptions = FlightOptions(), stepped: Stepping | None = None,
                 context: MissionContext | None = None,
                 serve: Callable[[FlightState, RequestInbox], Any] | None = None) -> None:
        self.mission = mission
        self.options = options
        self.stepped = stepped
        # The onboard API's state and inbox handed to ``serve`` (which returns what has ``stop()``) instead of an
        # HTTP server: a fleet flown in one process (executive.campaign.stepped_fleet) calls them, no socket between.
        self.serve = serve
        self.context = context if context is not None else flight_context(mission, options.resume, options.log)
        self._runner: Runner | None = None

    def nothing_left(self) -> FlightEnd | None:
        """A resumed flight whose log reached every PoI: its end, with nothing flown; else None."""
        return nothing_left(self.context, self.options.resume)

    def request_stop(self, reason: str) -> None:
        """Stop the flight as SIGTERM would (on_stop then says what a flying vehicle is commanded)."""
        if self._runner is not None:
            self._runner.request_stop(reason)

    def link_config(self) -> LinkConfig:
        """The mission's connection with what the options override (raises OSError for a tlog's name)."""
        o = self.options
        return dataclasses.replace(
            self.mission.connection, url=o.connect or self.mission.connection.url,
            baud=o.baud or self.mission.connection.baud, streams=False,
            tlog=str(flight_log_path(o.tlog, suffix=".tlog")) if o.tlog else None, signing_key=o.signing_key)

    def fly(self, link: MavlinkLink | None = None) -> FlightEnd:
        """Connect, fly to the end, and say how it ended; raises FlightError for what cannot be flown.

        Given ``link`` (open, its autopilot heard), the flight flies over it instead of connecting, and leaves it
        open: the options' connection, baud, tlog and signing key are the link's own then."""
        o, mission = self.options, self.mission
        kept = link is not None
        if link is None:
            opened = self._connect()
            if isinstance(opened, FlightEnd):
                return opened
            link, log_file = opened
        else:
            log_file = self._open_log()
        wrong = wrong_autopilot(mission, link)
        if wrong:
            if not kept:
                link.close()
            if log_file is not None:
                log_file.close()
            raise FlightError(wrong)
        link.request_streams()
        jsonl = None
        try:
            blackboard.reset()
            root = mission.build()
            if log_file is not None:
                drawn = tree_diagram(mission)
                jsonl = JsonLinesLog(log_file, {"diagram": {"source": drawn.source, "ids": drawn.ids}})

            def close_link() -> LinkTally:
                if not kept:
                    link.close()
                counts = link.signing_counts()
                return LinkTally(link.bad_frames, counts.as_dict() if counts is not None else None)

            timing = TickTiming(o.tick_hz or mission.tick_hz)
            if self.stepped is not None:
                timing = dataclasses.replace(timing, wait=self.stepped.wait)
            runner = self._runner = Runner(
                root, self.context, Aircraft(link.store.snapshot, Vehicle(link), close_link), timing,
                OnStop(mission.on_stop, mission.stop_action()), jsonl, mission.tree.inputs, [self._live_view()])
            try:
                api = self._start_api(runner, link)
                runner.serves_requests = api is not None
            except OSError as exc:
                assert o.api is not None
                raise FlightError(f"--api {o.api.given}: {exc}") from None
            result = self._run(runner, link, api)
        finally:
            if not kept:
                link.close()
            if log_file is not None and not log_file.closed:  # the run raised: keep what it logged
                if jsonl is not None:
                    jsonl.close()  # and unhooks its event handlers
                else:
                    log_file.close()
        if o.clock_scale != 1.0:
            result = on_flight_clock(result, o.clock_scale)
        return FlightEnd(result, result.line())

    def _connect(self) -> tuple[MavlinkLink, TextIO | None] | FlightEnd:
        """The link the options and the mission name, open, and the flight log; or the flight's end, no link."""
        from executive.mavlink.link import LinkError
        try:
            config = self.link_config()
        except OSError as exc:
            raise FlightError(f"--tlog {self.options.tlog}: {exc}") from None
        if not config.url:
            raise FlightError(f"{self.mission.path}: no connection url; give --connect URL")
        log_file = self._open_log()
        started = monotonic()
        try:
            return open_link(config, self.stepped), log_file
        except LinkError as exc:
            if log_file is not None:
                log_file.close()
            reason = str(exc)
            result = RunResult(Outcome.NO_LINK, reason, duration_s=monotonic() - started,
                               bad_frames=exc.bad_frames)
            return FlightEnd(result, f"no link: {reason}")

    def _open_log(self) -> TextIO | None:
        """The flight log, opened before connecting: a path that cannot be written is exit 2, nothing sent."""
        if not self.options.log:
            return None
        try:
            path = flight_log_path(self.options.log)
            # Buffered as the tlog is (link.open): by line on the machine's clock, by block on the stepped one.
            # The flight's recorder closes it.
            log_file = open(path, "x", buffering=1 if self.stepped is None else -1)  # noqa: SIM115
        except OSError as exc:
            raise FlightError(f"--log {self.options.log}: {exc}") from None
        log.info("flight log: %s", path)
        return log_file

    def _live_view(self) -> Any:
        if not self.options.watch:
            return None
        from executive.review.watch import LiveView
        view = LiveView.for_terminal(sys.stdout)
        if view is None:
            log.warning("--watch needs a terminal on stdout; no live view")
        elif not self.options.verbose:  # the view says what the INFO lines would; keep stderr to warnings
            for handler in logging.getLogger().handlers:
                handler.setLevel(max(handler.level, logging.WARNING))
        return view

    def _start_api(self, runner: Runner, link: MavlinkLink) -> ApiServer | None:
        """The onboard API for this flight, listening (or None without ``options.api``); raises OSError for a
        port in use."""
        api = self.options.api
        if api is None and self.serve is None:
            return None
        from executive.api.server import ApiServer
        from executive.api.state import FlightState
        mission = self.mission
        state = FlightState(mission.name, dict(mission.tree.inputs), mission.parameters, mission.geofence.as_json(),
                            tree_diagram(mission))
        state.read_key = blackboard.read
        state.link_info = lambda: _signing(link)
        runner.add_view(state)
        if self.serve is not None:
            served: ApiServer = self.serve(state, runner.inbox)
            return served
        assert api is not None
        server = ApiServer(state, runner.inbox, api.bind, api.token, tls=api.tls)
        server.start()
        return server

    def _run(self, runner: Runner, link: MavlinkLink, api: ApiServer | None) -> RunResult:
        """The runner's run, with what ends it early hooked up: the time limit, the link's wakes, the signals."""
        o = self.options
        limit = None
        if self.stepped is not None:
            self.stepped.on_limit = runner.request_stop
        elif o.time_limit_s is not None:
            limit = threading.Timer(o.time_limit_s, runner.request_stop,
                                    (f"the run did not end within {o.time_limit_s:g} s",))
            limit.daemon = True
            limit.start()
        link.store.on_safety_change = runner.wake.set
        link.on_protocol_event = runner.wake.set
        if o.stop_on_signals:
            def on_signal(signum: int, frame: FrameType | None) -> None:
                runner.request_stop(f"stopped by {signal.Signals(signum).name}")

            signal.signal(signal.SIGTERM, on_signal)
            signal.signal(signal.SIGINT, on_signal)
        try:
            return runner.run()
        finally:
            if limit is not None:
                limit.cancel()
            if api is not None:
                api.stop()


def _signing(link: Any) -> dict[str, Any]:
    counts = link.signing_counts()
    return {"signing": counts is not None, "counts": counts.as_dict() if counts is not None else None}
