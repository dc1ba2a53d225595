"""ArduCopter SITL (ArduPilot's firmware built as SITL) as a process: where it is, a free base port, its start
and its stop. The campaign's flights (executive.campaign.sitl) and the SITL tests (tests/sitl) launch it here."""

from __future__ import annotations

import os
import random
import signal
import socket
import subprocess
import time
from pathlib import Path
from typing import Any

SITL_ENV = "BTEXEC_SITL"
SPEEDUP = 10


def sitl_folder(given: str | None = None) -> Path:
    """Where ``arducopter`` and ``copter.parm`` are: ``given``, else ``$BTEXEC_SITL``, else the workplace's
    ``../shared/ardupilot-sitl`` beside the project."""
    if given:
        return Path(given)
    env = os.environ.get(SITL_ENV)
    if env:
        return Path(env)
    return Path(__file__).resolve().parents[3] / "shared" / "ardupilot-sitl"


def missing(folder: Path) -> str | None:
    """Why ``folder`` holds no runnable ArduCopter SITL, or None."""
    if not os.access(folder / "arducopter", os.X_OK):
        return f"ArduCopter SITL not found at {folder / 'arducopter'} (give --sitl DIR or set {SITL_ENV} to a " \
               f"folder with arducopter and copter.parm)"
    if not (folder / "copter.parm").is_file():
        return f"no copter.parm in {folder}"
    return None


# -- ports -----------------------------------------------------------------------------------------------------
def _ephemeral_range() -> tuple[int, int]:
    """The ports this machine hands out to connect() and bind(0) (Linux's ip_local_port_range)."""
    try:
        low, high = (int(v) for v in Path("/proc/sys/net/ipv4/ip_local_port_range").read_text().split())
        return low, high
    except (OSError, ValueError):
        return 32768, 60999


def _port_free(port: int) -> bool:
    with socket.socket() as s:
        try:
            s.bind(("0.0.0.0", port))  # SITL listens on all addresses
        except OSError:
            return False
    return True


def free_base_port() -> int:
    """A base port whose SERIAL0..2 ports (base, base+2, base+3) are all free, drawn from below the ephemeral
    range: ArduCopter binds SERIAL1 and SERIAL2 only once a client is on SERIAL0, and exits if either is taken
    by then. Inside the range, any connect() on the machine (the executive's own, to SERIAL0) may be given one
    of them in that gap; below it, nothing is given a port it did not ask for."""
    low, _ = _ephemeral_range()
    draw = random.Random()  # seeded from the OS: parallel workers draw differently
    top = min(low, 65536) - 4
    for _ in range(200):
        base = draw.randrange(10000, top) if top > 10000 else draw.randrange(1024, 65532)
        if all(_port_free(p) for p in (base, base + 2, base + 3)):
            return base
    raise RuntimeError("no free base port")


def wait_started(proc: subprocess.Popen[bytes], log_path: Path, line: str, timeout_s: float, who: str) -> None:
    """Until the autopilot's console log says ``line``; RuntimeError with the log's end if it dies or is late."""
    end = time.monotonic() + timeout_s
    while line not in log_path.read_text(errors="replace"):
        if proc.poll() is not None or time.monotonic() > end:
            raise RuntimeError(f"{who} did not start: {log_path.read_text(errors='replace')[-2000:]}")
        time.sleep(0.05)


def stop_process(proc: subprocess.Popen[bytes], grace_s: float) -> None:
    """SIGTERM to the autopilot's process id (each launcher execs it), SIGKILL after ``grace_s``."""
    if proc.poll() is None:
        os.kill(proc.pid, signal.SIGTERM)
        try:
            proc.wait(grace_s)
        except subprocess.TimeoutExpired:
            os.kill(proc.pid, signal.SIGKILL)
            proc.wait(5)


class ArduCopterSitl:
    """ArduCopter SITL from ``folder``, on a free base port, in ``workdir`` (where it writes eeprom.bin, logs/)."""

    kind = "arducopter"

    def __init__(self, workdir: Path, home: tuple[float, float, float], speedup: float = SPEEDUP,
                 params: dict[str, Any] | None = None, folder: Path | None = None) -> None:
        folder = folder or sitl_folder()
        self.base = free_base_port()
        self.url = f"tcp:127.0.0.1:{self.base}"           # SERIAL0: the executive's
        self.gcs_url = f"tcp:127.0.0.1:{self.base + 2}"   # SERIAL1: a ground station's
        self.workdir = workdir
        self.speedup = speedup
        self.home = home
        self.log_path = workdir / "arducopter.log"
        self._log = open(self.log_path, "w")
        defaults = str(folder / "copter.parm")
        if params:  # a second defaults file, read after ArduPilot's own (SITL takes a comma-separated list)
            extra = workdir / "flight.parm"
            extra.write_text("".join(f"{name} {value}\n" for name, value in params.items()))
            defaults += f",{extra}"
        self.proc = subprocess.Popen(
            [str(folder / "arducopter"), "--model", "+", "--speedup", f"{speedup:g}", "--base-port", str(self.base),
             "-I", "0", "--defaults", defaults, "-w", "--home", ",".join(f"{v:g}" for v in (*home, 0)),
             "--disable-fgview"],
            cwd=workdir, stdout=self._log, stderr=subprocess.STDOUT, start_new_session=True)
        try:
            wait_started(self.proc, self.log_path, "Waiting for connection", 20, "ArduCopter SITL")
        except BaseException:
            self.stop()
            raise

    def stop(self) -> None:
        stop_process(self.proc, grace_s=5)
        self._log.close()
