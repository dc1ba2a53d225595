"""PX4 SITL (PX4's flight stack with its SIH quadrotor) as a process, from the package's launcher: where it is, an
instance number no other PX4 on the machine holds, its start and its stop."""

from __future__ import annotations

import fcntl
import os
import subprocess
import threading
from collections.abc import Iterable
from pathlib import Path
from typing import Any

from executive.sitl.process import stop_process, udp_free, wait_started

PX4_ENV = "BTEXEC_PX4"
SPEEDUP = 10
INSTANCES = range(10)  # the launcher's 0-9: ports 14540+N (its API link) stay unique only up to 9
# Held while an instance is chosen and its PX4 takes its /tmp/px4_lock-N: two started at once in this process
# never pick the same one (across processes, the lock file itself and the ports' check decide).
_choosing = threading.Lock()


def px4_folder(given: str | None = None) -> Path:
    """Where ``run-px4-sih.sh`` and ``bin/px4`` are: ``given``, else ``$BTEXEC_PX4``, else the workplace's
    ``../shared/px4-sitl`` beside the project."""
    if given:
        return Path(given)
    env = os.environ.get(PX4_ENV)
    return Path(env) if env else Path(__file__).resolve().parents[3] / "shared" / "px4-sitl"


def px4_missing(folder: Path) -> str | None:
    """Why ``folder`` holds no runnable PX4 SITL, or None."""
    if not os.access(folder / "run-px4-sih.sh", os.X_OK):
        return (f"PX4 SITL not found at {folder / 'run-px4-sih.sh'} (set {PX4_ENV} to a folder with "
                f"run-px4-sih.sh and bin/px4)")
    return None


def instance_free(n: int) -> bool:
    """No PX4 holds instance ``n`` (its /tmp/px4_lock-N, held with flock while it runs) and its UDP ports are
    free (API 14540+N and 14580+N, GCS 18570+N, camera 14280+N, gimbal 13030+N, SIH display 19450+N)."""
    lock = Path(f"/tmp/px4_lock-{n}")
    if lock.exists():
        with open(lock, "a") as f:
            try:
                fcntl.flock(f, fcntl.LOCK_EX | fcntl.LOCK_NB)
                fcntl.flock(f, fcntl.LOCK_UN)
            except OSError:
                return False  # a running PX4 holds it
    return all(udp_free(p) for p in (14540 + n, 14580 + n, 18570 + n, 14280 + n, 13030 + n, 19450 + n))


def free_px4_instance(preferred: Iterable[int] = (), taken: Iterable[int] = ()) -> int:
    """An instance number no PX4 on this machine holds: the first free of ``preferred``, else of 0-9, never one of
    ``taken``."""
    skip = set(taken)
    for n in [*preferred, *INSTANCES]:
        if n in INSTANCES and n not in skip and instance_free(n):
            return n
    raise RuntimeError("no free PX4 instance (0-9)")


class Px4Sitl:
    """PX4 SITL with its SIH quadrotor, from the package's launcher, in ``workdir``/px4-N (a fresh vehicle).

    Its MAVLink system id is its instance number + 1 (the startup script sets MAV_SYS_ID after the environment's
    PX4_PARAM_* values, so no parameter changes it): ``sysid`` asks for the instance ``sysid - 1`` where that is
    free, and ``self.sysid`` says what it is. Its API link (the executive's) is ``udpin:127.0.0.1:14540+N``, its
    GCS link (a ground station's, taken by whoever sends first) ``udpout:127.0.0.1:18570+N``."""

    kind = "px4"

    def __init__(self, workdir: Path, home: tuple[float, float, float], speedup: float = SPEEDUP,
                 params: dict[str, Any] | None = None, folder: Path | None = None, sysid: int | None = None,
                 taken: Iterable[int] = ()) -> None:
        self.launcher = (folder or px4_folder()) / "run-px4-sih.sh"
        self.speedup = speedup
        self.home = home
        self.log_path = workdir / "px4.log"
        self._log = open(self.log_path, "w")  # noqa: SIM115 (the process's output, closed by stop())
        self._env = dict(os.environ, PX4_SIM_SPEED_FACTOR=str(speedup), PX4_HOME_LAT=f"{home[0]:.7f}",
                         PX4_HOME_LON=f"{home[1]:.7f}", PX4_HOME_ALT=str(home[2]), PX4_PARAM_SDLOG_MODE="-1")
        for name, value in (params or {}).items():
            self._env[f"PX4_PARAM_{name}"] = str(value)
        self.boots = 1
        with _choosing:
            self.instance = free_px4_instance([sysid - 1] if sysid else [], [s - 1 for s in taken])
            self.sysid = self.instance + 1
            self.api_port = 14540 + self.instance    # PX4 sends its "Onboard" link here: the executive's
            self.api_in_port = 14580 + self.instance  # ... and listens here (a relay sends here)
            self.url = f"udpin:127.0.0.1:{self.api_port}"
            self.gcs_url = f"udpout:127.0.0.1:{18570 + self.instance}"
            self.workdir = workdir / f"px4-{self.instance}"
            self._launch()

    def _launch(self) -> None:
        self.proc = subprocess.Popen([str(self.launcher), str(self.instance), str(self.workdir)], env=self._env,
                                     stdout=self._log, stderr=subprocess.STDOUT, start_new_session=True)
        try:
            wait_started(self.proc, self.log_path, "Startup script returned successfully", 30, "PX4 SITL")
        except BaseException:
            stop_process(self.proc, grace_s=10)
            raise

    def power_cycle(self) -> None:
        """PX4 stopped and started again on the same instance and working folder (its parameters and stored
        mission kept), as a Pixhawk that browned out: PX4 SITL refuses MAV_CMD_PREFLIGHT_REBOOT_SHUTDOWN
        (COMMAND_ACK DENIED, seen on this build), so this is the only reboot it has."""
        stop_process(self.proc, grace_s=10)
        self._log.close()
        self.log_path = self.log_path.with_name(f"px4-boot{self.boots + 1}.log")
        self._log = open(self.log_path, "w")  # noqa: SIM115 (the process's output, closed by stop())
        self._launch()
        self.boots += 1

    def stop(self) -> None:
        stop_process(self.proc, grace_s=10)
        self._log.close()
