import sys
from pathlib import Path

import pytest

sys.path.insert(0, str(Path(__file__).resolve().parent.parent))

from tests.fakes import Board

ROOT = Path(__file__).resolve().parent.parent
SHARED = ROOT.parent / "shared"

# A test that talks MAVLink to something running beside it (the simulator, a peer autopilot, MAVSDK,
# SITL, a bt-exec process) takes seconds: it is `slow`, and `pytest -m "not slow"` is the edit-test loop.
SLOW_FIXTURES = {"make_sim", "connect", "arducopter", "ground_station", "gcs_for", "peer"}


# With `-n 2 --dist loadgroup` (pytest-xdist), what runs one after another in one worker: each real autopilot takes
# most of a core at its speed-up (PX4 SITL about 0.8 of one at 10x, on the ground); the simulator's flights, the
# benchmarks' quick run and the rest share the other, and this one once the autopilots are done. The real
# autopilots are the longest stretch of CI's run: a new SITL test must pay for itself.
HEAVY = ("tests/sitl/",)


def pytest_collection_modifyitems(config, items):
    for item in items:
        if SLOW_FIXTURES & set(item.fixturenames) or "sitl" in item.keywords:
            item.add_marker(pytest.mark.slow)
        if item.nodeid.startswith(HEAVY):
            item.add_marker(pytest.mark.xdist_group("heavy"))
    items.sort(key=_longest_first)


def _longest_first(item) -> tuple[bool, float]:
    """The workers take tests in this order: the flights first, those allowed the longest (their timeout) first,
    and the tests of milliseconds last, so that the workers end together rather than one of them flying its last
    minute alone. The sort is stable: each test keeps its place among its equals."""
    mark = item.get_closest_marker("timeout")
    allowed = float(mark.args[0]) if mark is not None and mark.args else 60.0
    return "slow" not in item.keywords, -allowed


@pytest.fixture(autouse=True)
def _root_logging_restored():
    """The CLI points the root logger at the sys.stderr of its moment (under pytest, that test's capture):
    give the next test the handlers it had, so a link left reading never writes to a closed stream."""
    import logging
    root = logging.getLogger()
    handlers, level = list(root.handlers), root.level
    yield
    root.handlers[:] = handlers
    root.setLevel(level)


@pytest.fixture
def board():
    return Board()


@pytest.fixture
def make_sim(tmp_path):
    """Start an in-process simulator on an ephemeral UDP port; stopped after the test."""
    from executive.sim.autopilot import SimAutopilot
    from executive.sim.faults import parse_fault
    from executive.sim.transport import UdpTransport
    from executive.sim.vehicle_model import Config

    started = []

    def make(faults=(), speedup=1.0, seed=1, trace=True, capacity=None, params=None, autopilot="ardupilot", **cfg):
        cfg.setdefault("gps_delay_s", 0.0)
        cfg.setdefault("prearm_s", 0.0)
        cfg.setdefault("boot_s", 0.0)
        path = tmp_path / f"trace{len(started)}.jsonl" if trace else None
        sim = SimAutopilot(UdpTransport("127.0.0.1", 0, seed=seed), Config(**cfg), speedup,
                           [parse_fault(f) for f in faults], capacity, path, params, autopilot)
        sim.trace_path = path
        started.append(sim.start())
        return sim

    yield make
    for s in started:
        s.stop()


@pytest.fixture
def connect():
    """Open executive links to a URL; closed after the test."""
    from executive.mavlink.link import MavlinkLink
    from executive.mavlink.link_config import LinkConfig

    links = []

    def make(url, **kw):
        lk = MavlinkLink(LinkConfig(url=url, **kw))
        lk.open()
        assert lk.wait_autopilot(10), f"no autopilot on {url}"
        links.append(lk)
        return lk

    yield make
    for lk in links:
        lk.close()


def sim_url(sim) -> str:
    return f"udpout:127.0.0.1:{sim.transport.address[1]}"


def read_trace(path):
    import json
    return [json.loads(line) for line in open(path)]
