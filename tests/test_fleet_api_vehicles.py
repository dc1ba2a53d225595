"""A fleet of executives already running (as on each vehicle's own Pi under systemd): each a `bt-exec run --sim
--api` over TLS with a certificate from `bt-exec api-cert`, the fleet file naming their `api:` addresses, one
verified against a CA (`ca:`), the other by its pinned fingerprint (`fingerprint:`). The coordinator adds each
one's share of the work through its API and flies them to the end."""

from __future__ import annotations

import json
import re
import subprocess
import sys
from pathlib import Path
from typing import Any

import pytest
import yaml

from tests.conftest import ROOT
from tests.flights import TOKEN, ApiFlight

pytest.importorskip("aiohttp")
pytest.importorskip("ortools")
HOMES = ((-30.0720, -51.1200), (-30.0720, -51.11990))  # about 10 m apart


def certificate(folder: Path) -> tuple[Path, Path, str]:
    cert, key = folder / f"{folder.name}.pem", folder / f"{folder.name}.key"
    made = subprocess.run([sys.executable, "-m", "executive.cli", "api-cert", str(cert), str(key)], cwd=ROOT,
                          capture_output=True, text=True, timeout=60)
    assert made.returncode == 0, made.stderr
    fingerprint = re.search(r"^fingerprint: (sha256:\S+)", made.stdout, re.M)
    assert fingerprint, made.stdout
    return cert, key, fingerprint.group(1)


def own_mission(folder: Path, home: tuple[float, float], altitude_m: float) -> Path:
    """What the vehicle's executive flies on its own: the flagship survey's tree and parameters, one PoI of
    its own above its home held a while (the fleet's work comes through its API)."""
    mission = yaml.safe_load((ROOT / "missions" / "survey.yaml").read_text())
    mission["tree"] = str(ROOT / "trees" / "survey.yaml")
    mission["parameters"]["altitude_m"] = altitude_m
    mission["pois"] = [{"lat": home[0] + 0.0002, "lon": home[1], "hold_s": 600, "name": "standby"}]
    path = folder / "own.yaml"
    path.write_text(yaml.safe_dump(mission, sort_keys=False))
    return path


def has_home(state: dict[str, Any]) -> bool:
    return (state.get("telemetry") or {}).get("home_lat_deg") is not None


@pytest.mark.slow
@pytest.mark.timeout(240)
def test_executives_already_running_over_tls_are_given_their_share_and_flown_to_the_end(tmp_path: Path) -> None:
    flights = []
    try:
        for k, (name, home) in enumerate(zip(("alpha", "bravo"), HOMES)):
            folder = tmp_path / name
            folder.mkdir()
            cert, key, fingerprint = certificate(folder)
            mission = own_mission(folder, home, 40.0 + 5 * k)
            flight = ApiFlight(mission, None, folder, "--sim", f"--sim-home={home[0]},{home[1]},70",
                               "--sim-sysid", str(k + 1), "--speedup", "10", "--api-cert", str(cert),
                               "--api-key", str(key), log=str(folder / "flight.jsonl"))
            from executive.api.client import ApiClient
            flight.api = ApiClient(flight.url, token=TOKEN, fingerprint=fingerprint)
            flights.append((flight, cert, fingerprint))
        for flight, _, _ in flights:
            flight.wait_for("a home", has_home, timeout_s=60)
        (alpha, alpha_cert, _), (bravo, _, bravo_print) = flights
        assert alpha.url.startswith("https://127.0.0.1:") and bravo.url.startswith("https://127.0.0.1:")
        fleet = {"name": "systemd fleet", "mission": str(ROOT / "missions" / "survey.yaml"),
                 "vehicles": [{"name": "alpha", "api": alpha.url, "token_file": str(tmp_path / "alpha" / "api.token"),
                               "ca": str(alpha_cert)},
                              {"name": "bravo", "api": bravo.url, "token_file": str(tmp_path / "bravo" / "api.token"),
                               "fingerprint": bravo_print}],
                 "work": {"file": str(ROOT / "missions" / "path.poi"), "format": "float64"},
                 "separation": {"layer_m": 5, "horizontal_m": 15}, "lost_after_s": 10}
        path = tmp_path / "fleet.yaml"
        path.write_text(yaml.safe_dump(fleet, sort_keys=False))
        run = tmp_path / "run"
        done = subprocess.run([sys.executable, "-m", "executive.cli", "fleet", str(path), "--out", str(run),
                               "--json"], cwd=ROOT, capture_output=True, text=True, timeout=200)
        (run / "fleet.err").write_text(done.stderr)
        assert done.stdout.strip(), done.stderr[-3000:]
        s = json.loads(done.stdout.strip().splitlines()[-1])
        assert [p["times_flown"] for p in s["pois"]] == [1] * 10, (s["pois"], done.stderr[-3000:])
        assert {p["flown_by"] for p in s["pois"]} == {"alpha", "bravo"}  # both took a share
        assert [v["state"] for v in s["vehicles"]] == ["completed"] * 2, s["vehicles"]
        assert done.returncode == s["exit_code"] == 0, done.stderr[-3000:]
        for flight, _, _ in flights:  # each executive's own run: its PoI and its share, landed
            code, summary = flight.summary(timeout_s=60)
            assert code == 0 and summary["result"] == "completed", summary
            assert summary["changes"]["added"], summary["changes"]
    finally:
        for flight, _, _ in flights:
            if flight.proc.poll() is None:
                flight.proc.kill()
