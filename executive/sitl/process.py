"""What every SITL process needs: free ports, its start seen in its console log, its stop by its process id."""

from __future__ import annotations

import os
import random
import signal
import socket
import subprocess
import time
from pathlib import Path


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


def udp_free(port: int, host: str = "0.0.0.0") -> bool:
    with socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as s:
        try:
            s.bind((host, port))
        except OSError:
            return False
    return True
