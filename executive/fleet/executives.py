"""One executive per vehicle, each an ordinary ``bt-exec run`` in its own process and session, held at its start.

The coordinator writes each vehicle's mission file into the run folder with a tree that first waits for the input
``fleet_start`` (WaitForStart) and then flies the mission's own tree, and starts ``bt-exec run`` on it with its
onboard API on a loopback port and a fresh token. The pause of the API is refused before take-off (nothing is
flying to hold), while an input the tree declares is set at any tick, so the input is the gate: once every
executive has found its autopilot (its API answers, which it serves only after the first HEARTBEAT) the
coordinator sets it on all of them; if one cannot be reached, none is released and nothing flies.

Each executive runs in a session of its own (``start_new_session``), its output in files of the run folder, not
a pipe: a coordinator killed, or a terminal's Ctrl-C, leaves every vehicle flying its part to the end.
``executives.json`` in the run folder names each one (its API, token, process, files), for ``--attach``.
"""

from __future__ import annotations

import json
import os
import secrets
import socket
import subprocess
import sys
from collections.abc import Sequence
from dataclasses import asdict, dataclass
from pathlib import Path
from typing import Any

import yaml

from executive.api.client import ApiClient, ApiError
from executive.fleet.leases import HOLD_INPUT, TAKEOFF_LEASE_S

START_INPUT = "fleet_start"
RECORD = "executives.json"
# An executive flown in this process on the stepped clock (executive.campaign.stepped_fleet): its url, and by url
# its API (``client(timeout_s)``, ``alive()``) that calls the onboard API's state and inbox with no socket between.
IN_PROCESS = "stepped:"
in_process: dict[str, Any] = {}


@dataclass
class Executive:
    """One vehicle's executive: where its API answers, and (when the coordinator started it) its process."""

    name: str
    url: str
    token_file: str | None
    pid: int | None = None
    mission: str | None = None
    out: str | None = None  # its stdout: the run's --json summary at the end
    err: str | None = None
    log: str | None = None
    tlog: str | None = None
    started: bool = False  # started by a coordinator (else: an API given in the fleet file)
    ca: str | None = None  # an https:// API's certificate: its CA, or its pinned fingerprint
    fingerprint: str | None = None

    def client(self, timeout_s: float = 5.0) -> ApiClient:
        if self.url.startswith(IN_PROCESS):
            return in_process[self.url].client(timeout_s)  # type: ignore[no-any-return]
        return ApiClient(self.url, token_file=self.token_file, timeout_s=timeout_s, ca_file=self.ca,
                         fingerprint=self.fingerprint)

    def alive(self) -> bool | None:
        """Whether its process still runs (None: not ours to tell)."""
        if self.url.startswith(IN_PROCESS):
            return in_process[self.url].alive()  # type: ignore[no-any-return]
        if self.pid is None:
            return None
        try:
            done, _ = os.waitpid(self.pid, os.WNOHANG)  # our child: reap it (else a zombie looks alive)
            if done:
                return False
        except ChildProcessError:  # another coordinator's child (--attach): ask the kernel
            pass
        try:
            os.kill(self.pid, 0)
        except ProcessLookupError:
            return False
        except PermissionError:
            return True
        return not _zombie(self.pid)

    def summary(self) -> dict[str, Any] | None:
        """The run's own summary (``bt-exec run --json``), once it has ended."""
        if self.out is None:
            return None
        try:
            lines = [line for line in Path(self.out).read_text().splitlines() if line.startswith("{")]
        except OSError:
            return None
        if not lines:
            return None
        try:
            found: dict[str, Any] = json.loads(lines[-1])
        except ValueError:
            return None
        return found

    def release(self) -> bool:
        """Set the start input (the gate); True when the executive accepted it."""
        try:
            return self.client().set_input(START_INPUT, True, wait_s=5).accepted
        except ApiError:
            return False


def _zombie(pid: int) -> bool:
    try:
        return Path(f"/proc/{pid}/stat").read_text().rsplit(")", 1)[1].split()[0] == "Z"
    except (OSError, IndexError):
        return False


# An executive's API port: drawn at random below Linux's ephemeral range (32768-60999), where no outgoing
# connection takes a port. A port asked of the kernel (bind to 0, then closed) is handed out again to the next
# process that asks, before the executive has bound it: two fleets started at once on one machine (a campaign's
# workers, two Ray nodes) gave two executives the same port, and one coordinator then polled the other fleet's
# vehicle, whose state its API serves without a token.
API_PORTS = range(20000, 32768)


def free_port(tries: int = 200) -> int:
    """A port on loopback nobody holds now, drawn at random from API_PORTS."""
    draw = secrets.SystemRandom()
    for _ in range(tries):
        port = draw.randrange(API_PORTS.start, API_PORTS.stop)
        with socket.socket() as s:
            try:
                s.bind(("127.0.0.1", port))
            except OSError:
                continue
            return port
    raise RuntimeError(f"no free port on 127.0.0.1 in {API_PORTS.start}-{API_PORTS.stop - 1} after {tries} tries")


def gated_tree(base_tree: Path, out: Path) -> Path:
    """A tree file at ``out``: WaitForStart on ``fleet_start`` (and ``fleet_hold``, the hold to take off in turn,
    lapsing after TAKEOFF_LEASE_S unrenewed; beside it ChangeOnGround: PoIs added while the vehicle waits for its
    release or its turn join its mission), then ``base_tree`` as a subtree, with the base
    tree's parameters passed through (so the mission's values reach it as they would)."""
    text = base_tree.read_text()
    key = (str(base_tree), str(base_tree.resolve()), text)
    if key not in _GATED:  # a campaign gates one tree for each vehicle of each mission: PyYAML's parse once
        _GATED.clear()
        _GATED[key] = _gated_text(base_tree, text)
    out.write_text(_GATED[key])
    return out


_GATED: dict[tuple[str, str, str], str] = {}  # the last base tree gated (its paths, its text): the gated text


def _gated_text(base_tree: Path, text: str) -> str:
    base = yaml.safe_load(text) or {}
    params = dict(base.get("parameters") or {})
    doc = {
        "description": f"{base_tree.name}, held on the ground until the fleet's coordinator releases it",
        "inputs": {START_INPUT: {"type": "bool", "doc": "the coordinator's release: every vehicle is reachable"},
                   HOLD_INPUT: {"type": "int", "minimum": 0, "doc": "released, but held to take off in turn while "
                                "not 0; the coordinator renews the hold by changing the number (executive.fleet."
                                "leases)"}},
        "parameters": {name: ({"doc": spec["doc"]} if isinstance(spec, dict) and "doc" in spec else spec)
                       for name, spec in params.items()},
        "root": {"sequence": {"name": "Fleet", "memory": True, "children": [
            {"parallel": {"name": "Fleet start", "policy": "one", "children": [
                {"WaitForStart": {"name": "Wait for the release", "start": START_INPUT, "hold": HOLD_INPUT,
                                  "hold_lease_s": TAKEOFF_LEASE_S}},
                *ground_changes(text, params)]}},
            {"subtree": {"file": str(base_tree.resolve()), "parameters": {n: f"${n}" for n in params}}},
        ]}},
    }
    return yaml.safe_dump(doc, sort_keys=False)


# ChangeOnGround's ports a survey-like tree's parameters of the same name feed (its ``route`` feeds ``method``).
GROUND_PORTS = {"method": "route", **{n: n for n in (
    "end", "altitude_m", "hold_s", "cruise_speed_mps", "endurance_min", "battery_reserve_pct", "max_distance_m",
    "replan", "max_added_pois")}, "verify": "verify_upload", "timeout_s": "upload_timeout_s",
    "item_timeout_s": "upload_item_timeout_s", "retries": "upload_retries"}


def ground_changes(base_text: str, params: dict[str, Any]) -> list[dict[str, Any]]:
    """ChangeOnGround beside the wait for the release, fed the base tree's own route parameters, where the base
    tree (its text ``base_text``) takes PoIs added on the ground itself (it has a ChangeOnGround); else nothing."""
    if "ChangeOnGround" not in base_text:
        return []
    return [{"ChangeOnGround": {port: f"${name}" for port, name in GROUND_PORTS.items() if name in params}}]


def start_executive(name: str, mission_doc: dict[str, Any], base_tree: Path, folder: Path,
                    connect: str | None, extra: Sequence[str] = (), bt_exec: Sequence[str] | None = None) -> Executive:
    """Write the vehicle's mission (gated) and token into ``folder`` and start its ``bt-exec run``."""
    doc = dict(mission_doc)
    doc["tree"] = gated_tree(base_tree, folder / f"{name}.tree.yaml").name  # beside the mission, as it resolves it
    mission = folder / f"{name}.mission.yaml"
    mission.write_text(yaml.safe_dump(doc, sort_keys=False))
    token = folder / f"{name}.token"
    token.write_text(secrets.token_urlsafe(24) + "\n")
    token.chmod(0o600)
    port = free_port()
    ex = Executive(name, f"http://127.0.0.1:{port}", str(token), mission=str(mission),
                   out=str(folder / f"{name}.out.json"), err=str(folder / f"{name}.err.log"),
                   log=str(folder / f"{name}.flight.jsonl"), tlog=str(folder / f"{name}.tlog"), started=True)
    command = [*(bt_exec or (sys.executable, "-m", "executive.cli")), "run", str(mission),
               "--api", f"127.0.0.1:{port}", "--api-token", str(token), "--json",
               "--log", ex.log or "", "--tlog", ex.tlog or ""]
    if connect:
        command += ["--connect", connect]
    command += list(extra)
    with open(ex.out or os.devnull, "w") as out, open(ex.err or os.devnull, "w") as err:
        process = subprocess.Popen(command, stdin=subprocess.DEVNULL, stdout=out, stderr=err,
                                   start_new_session=True, close_fds=True)
    ex.pid = process.pid
    return ex


def write_record(folder: Path, executives: Sequence[Executive], extra: dict[str, Any]) -> None:
    path = folder / RECORD
    from executive.fleet import runtime
    runtime.write_whole(path, json.dumps({**extra, "executives": [asdict(e) for e in executives]}, indent=1))


def read_record(folder: Path) -> tuple[list[Executive], dict[str, Any]]:
    data = json.loads((folder / RECORD).read_text())
    return [Executive(**e) for e in data.pop("executives")], data


def stop(ex: Executive) -> None:
    """End an executive the coordinator started that never took off (SIGTERM: on_stop does nothing on the
    ground)."""
    if ex.started and ex.pid is not None and ex.alive():
        try:
            os.kill(ex.pid, 15)
        except ProcessLookupError:
            pass
