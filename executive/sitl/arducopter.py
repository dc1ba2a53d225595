"""ArduCopter SITL (ArduPilot's firmware built as SITL) as a process: where it is, a free base port, its start
and its stop. The campaign's flights (executive.campaign.sitl_target), the fleets (executive.sitl.fleet) and the
SITL tests (tests/sitl) launch it here."""

from __future__ import annotations

import os
import subprocess
from pathlib import Path
from typing import Any

from executive.sitl.process import free_base_port, stop_process, wait_started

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


class ArduCopterSitl:
    """ArduCopter SITL from ``folder``, on a free base port, in ``workdir`` (where it writes eeprom.bin, logs/).

    ``instance`` is its ``-I``: with ``--base-port`` given, its TCP ports are the base port's (measured), but its
    own UDP ports (SITL input 5501+10·N, IRLock 9005+10·N) move with it, so instances side by side each take
    their own. ``sysid`` is its ``SYSID_THISMAV`` (ArduPilot's MAVLink system id; 1 in copter.parm)."""

    kind = "arducopter"

    def __init__(self, workdir: Path, home: tuple[float, float, float], speedup: float = SPEEDUP,
                 params: dict[str, Any] | None = None, folder: Path | None = None, instance: int = 0,
                 sysid: int | None = None) -> None:
        folder = folder or sitl_folder()
        self.base = free_base_port()
        self.url = f"tcp:127.0.0.1:{self.base}"           # SERIAL0: the executive's
        self.gcs_url = f"tcp:127.0.0.1:{self.base + 2}"   # SERIAL1: a ground station's
        self.workdir = workdir
        self.speedup = speedup
        self.home = home
        self.instance = instance
        self.sysid = sysid or 1
        self.log_path = workdir / "arducopter.log"
        self._log = open(self.log_path, "w")  # noqa: SIM115 (the process's output, closed by stop())
        defaults = str(folder / "copter.parm")
        params = dict(params or {})
        if sysid is not None:
            params["SYSID_THISMAV"] = sysid
        if params:  # a second defaults file, read after ArduPilot's own (SITL takes a comma-separated list)
            extra = workdir / "flight.parm"
            extra.write_text("".join(f"{name} {value}\n" for name, value in params.items()))
            defaults += f",{extra}"
        self.proc = subprocess.Popen(
            [str(folder / "arducopter"), "--model", "+", "--speedup", f"{speedup:g}", "--base-port", str(self.base),
             "-I", str(instance), "--defaults", defaults, "-w", "--home", f"{home[0]:.7f},{home[1]:.7f},{home[2]:g},0",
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
