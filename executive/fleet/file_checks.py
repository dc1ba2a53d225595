"""The fleet file's keys each checked in its form, with file:line: settings, a vehicle's link (connection or
onboard API), its home, its parameters over the mission's."""

from __future__ import annotations

import re
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from executive.mavlink.link_config import url_problem
from executive.mission.types import check_coordinate
from executive.schema.checker import Checker
from executive.schema.ports import Port
from executive.schema.yaml_source import Loc, Located

VEHICLE_KEYS = {
    "name": "the vehicle's name (letters, digits, - and _)",
    "connection": "a pymavlink URL the coordinator runs `bt-exec run` on (or give api)",
    "api": "the onboard API of an executive already running on the vehicle: http(s)://HOST:PORT (or give "
           "connection)",
    "token_file": "with api: the API's token file, relative to this file",
    "ca": "with an https api: the CA certificate (PEM) its certificate is verified against",
    "fingerprint": "with an https api: its certificate's pinned SHA-256, sha256:AB:CD:... (32 bytes)",
    "autopilot": "ardupilot | px4 | any (default: the mission's)",
    "sysid": "the system id expected on that connection, 1..255",
    "home": "[lat, lon] or [lat, lon, alt_m]: where it takes off, for plan and check without a vehicle",
    "parameters": "the mission parameters that differ for this vehicle (endurance_min, battery_reserve_pct, ...)",
    "tree": "a tree file of its own, relative to this file (default: the mission's)",
}
FINGERPRINT_FORM = re.compile(r"sha256:([0-9A-Fa-f]{2}:){31}[0-9A-Fa-f]{2}$")


@dataclass(frozen=True)
class VehicleApi:
    """An executive already running on the vehicle's own Pi, reached through its onboard API."""

    url: str
    token_file: Path | None = None
    ca: Path | None = None
    fingerprint: str | None = None


def settings(node: Located | None, what: str, ports: Sequence[Port], checker: Checker) -> dict[str, Any]:
    values = {p.name: p.default for p in ports}
    if node is None:
        return values
    if checker.mapping(node, what, {p.name: p.expected() for p in ports}):
        values.update({p.name: checker.setting(node.value, p) for p in ports})
    return values


def link_of(v: dict[str, Located], node: Located, path: Path, checker: Checker) -> tuple[str | None, VehicleApi | None]:
    """(connection, api): exactly one of them, each in its form."""
    if ("connection" in v) == ("api" in v):
        checker.error(node.loc, "a vehicle needs exactly one of connection (a pymavlink URL the coordinator runs "
                                "bt-exec run on) or api (an executive already running on it)"
                      + ("; it has both" if "connection" in v else "; it has neither"))
        return None, None
    api_only = [k for k in ("token_file", "ca", "fingerprint") if k in v and "api" not in v]
    for key in api_only:
        checker.error(v[key].loc, f"{key} is for an api vehicle; this one has a connection")
    if "connection" in v:
        url = v["connection"].value
        problem = url_problem(url) if isinstance(url, str) and url else "expected a pymavlink URL"
        if problem:
            checker.error(v["connection"].loc, f"connection: {problem}")
            return None, None
        return url, None
    url = v["api"].value
    if not isinstance(url, str) or not re.match(r"https?://[^/\s:]+(:\d{1,5})?/?$", url):
        checker.error(v["api"].loc, f"api {url!r}: expected http://HOST:PORT or https://HOST:PORT")
        return None, None
    files: dict[str, Path | None] = {}
    for key in ("token_file", "ca"):
        files[key] = None
        if key in v:
            value = v[key].value
            if not isinstance(value, str) or not (path.parent / value).is_file():
                checker.error(v[key].loc, f"{key} {value!r}: no such file (looked for {path.parent / str(value)})")
                continue
            files[key] = (path.parent / value).resolve()
    fingerprint = v["fingerprint"].value if "fingerprint" in v else None
    if fingerprint is not None and (not isinstance(fingerprint, str) or not FINGERPRINT_FORM.match(fingerprint)):
        checker.error(v["fingerprint"].loc, f"fingerprint {fingerprint!r}: expected {VEHICLE_KEYS['fingerprint']}")
    if url.startswith("http://") and (files["ca"] or fingerprint):
        checker.error(v["api"].loc, "ca and fingerprint verify an https api; this one is http://")
    return None, VehicleApi(url.rstrip("/"), files["token_file"], files["ca"], fingerprint)


def home_of(node: Located | None, checker: Checker) -> tuple[float, float, float] | None:
    if node is None:
        return None
    values = node.plain() if node.is_list else None
    if (not values or len(values) not in (2, 3)
            or not all(isinstance(x, (int, float)) and not isinstance(x, bool) for x in values)):
        checker.error(node.loc, f"home: expected {VEHICLE_KEYS['home']}")
        return None
    problem = check_coordinate(float(values[0]), float(values[1]))
    if problem:
        checker.error(node.loc, f"home: {problem}")
        return None
    return float(values[0]), float(values[1]), float(values[2]) if len(values) == 3 else 0.0


def given_parameters(mission_doc: Located | None, own: Located | None, node: Located,
                     checker: Checker) -> Located | None:
    """The mission's parameters with the vehicle's over them, each keeping the place it was written."""
    base = mission_doc.value.get("parameters") if mission_doc is not None and mission_doc.is_map else None
    values: dict[str, Located] = dict(base.value) if base is not None and base.is_map else {}
    locs: dict[str, Loc] = dict(base.key_locs) if base is not None and base.is_map else {}
    if own is not None:
        if not own.is_map:
            checker.error(own.loc, "parameters must be a mapping of name: value")
            return None
        values.update(own.value)
        locs.update(own.key_locs)
    return Located(values, own.loc if own is not None else node.loc, locs)


