"""Run the simulator as a child process (``--sim``), for a separate GIL and clean isolation."""

from __future__ import annotations

import subprocess
import sys
import threading


class SimProcess:
    """``python -m executive.sim --listen udpin:127.0.0.1:0 ...``; ``url`` is where to connect.

    With ``--pty`` among ``args``, ``url`` is the pty's device."""

    def __init__(self, args: list[str], start_timeout_s: float = 10.0):
        where = [] if "--pty" in args else ["--listen", "udpin:127.0.0.1:0"]
        # Its stdin is a pipe from this process: when this process ends, even by SIGKILL, the pipe closes and
        # the simulator stops (--exit-with-stdin), never left running on its own.
        self.proc = subprocess.Popen([sys.executable, "-m", "executive.sim", *where, "--exit-with-stdin", *args],
                                     stdin=subprocess.PIPE, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
        line = self._first_line(start_timeout_s)
        if line.startswith("pty /dev/"):  # --pty: the device to open as a serial port
            self.listen = self.url = line.split()[1].rstrip(":")
            return
        if not line.startswith("listening on udpin:"):
            err = self.proc.stderr.read() if self.proc.stderr and self.proc.poll() is not None else ""
            self.stop()
            raise RuntimeError(f"simulator did not start: {line.strip() or err.strip()}")
        self.listen = line.split()[2].rstrip(":")
        _, host, port = self.listen.split(":")
        self.url = f"udpout:{host}:{port}"

    def _first_line(self, timeout: float) -> str:
        box: list[str] = []
        stdout = self.proc.stdout
        assert stdout is not None
        t = threading.Thread(target=lambda: box.append(stdout.readline()), daemon=True)
        t.start()
        t.join(timeout)
        return box[0] if box else ""

    def stop(self) -> None:
        if self.proc.poll() is None:
            self.proc.terminate()
            try:
                self.proc.wait(5)
            except subprocess.TimeoutExpired:
                self.proc.kill()
                self.proc.wait()

    def __enter__(self) -> SimProcess:
        return self

    def __exit__(self, *exc: object) -> None:
        self.stop()
