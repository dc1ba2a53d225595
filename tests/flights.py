"""A flight of bt-exec with its onboard API, as a program beside it on the companion computer would drive it: the
run in a child process, its API found from its log line, a client with the token."""

from __future__ import annotations

import json
import re
import subprocess
import sys
import threading
import time
from collections.abc import Callable
from pathlib import Path
from typing import Any

from executive.api.client import ApiClient, ApiError
from tests.conftest import ROOT

TOKEN = "test-token-0123456789abcdef"


class ApiFlight:
    """``bt-exec run MISSION --connect URL --api 127.0.0.1:0 --api-token FILE --json --log LOG`` in a child."""

    def __init__(self, mission: str | Path, url: str | None, tmp_path: Path, *extra: str,
                 log: str | None = None) -> None:
        """``url`` None: ``extra`` says what it flies (``--sim ...``)."""
        token = tmp_path / "api.token"
        token.write_text(TOKEN + "\n")
        self.log = tmp_path / "flight.jsonl"
        self.proc = subprocess.Popen(
            [sys.executable, "-m", "executive.cli", "run", str(mission), *(["--connect", url] if url else []),
             "--json", "--log", log or str(self.log), "--api", "127.0.0.1:0", "--api-token", str(token), *extra],
            cwd=ROOT, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
        self.err: list[str] = []
        self._url = threading.Event()
        self.url = ""
        threading.Thread(target=self._read_err, daemon=True).start()
        if not self._url.wait(60):
            self.proc.kill()
            raise AssertionError("no onboard API line: " + "".join(self.err[-30:]))
        self.api = ApiClient(self.url, token=TOKEN)

    def _read_err(self) -> None:
        assert self.proc.stderr is not None
        for line in self.proc.stderr:
            self.err.append(line)
            m = re.search(r"onboard API on (https?://\S+)", line)
            if m:
                self.url = m.group(1)
                self._url.set()

    def wait_for(self, what: str, cond: Callable[[dict[str, Any]], bool], timeout_s: float = 120) -> dict[str, Any]:
        end = time.monotonic() + timeout_s
        state: dict[str, Any] = {}
        while time.monotonic() < end and self.proc.poll() is None:
            try:
                state = self.api.state()
            except ApiError:  # the run ended between the poll and the request
                time.sleep(0.5)
                continue
            if cond(state):
                return state
            time.sleep(0.1)
        raise AssertionError(f"never {what}: {state.get('progress')}\n{''.join(self.err[-40:])}")

    def summary(self, timeout_s: float = 240) -> tuple[int, dict[str, Any]]:
        out, _ = self.proc.communicate(timeout=timeout_s)
        return self.proc.returncode, json.loads(out.strip().splitlines()[-1])

    def stderr(self) -> str:
        return "".join(self.err)


def running(state: dict[str, Any], leaf: str) -> bool:
    return any(n["name"] == leaf and n["status"] == "RUNNING" for n in state["tree"])
