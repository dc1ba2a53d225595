"""What the onboard API takes from outside, checked: where it listens, its token, a client's rate, and the fields of
a request (a PoI, a number in range), each refusal naming the field (a 400)."""

from __future__ import annotations

import ipaddress
import math
import re
import time
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from executive.mission.types import Poi, check_poi_position

DEFAULT_WAIT_S = 5.0  # how long a write waits for the tree's verdict (wait_s)
MAX_WAIT_S = 30.0
# A pause's lease (for_s): it resumes by itself this long after the last pause, unless paused again. From 1 s (a
# few ticks: shorter lapses between two renewals however fast they come) to 600 s (a hover that long has spent
# half a small pack; a hold for longer is an operator's pause, without a lease, ended only by a resume).
PAUSE_FOR_S = (1.0, 600.0)


class BadField(ValueError):
    def __init__(self, field: str, message: str) -> None:
        super().__init__(f"{field}: {message}")
        self.field = field


@dataclass
class Bind:
    """Where the API listens: ``host:port`` (port 0: any free one) or ``unix:/path``."""

    host: str | None = None
    port: int = 0
    unix: str | None = None

    @classmethod
    def parse(cls, text: str) -> Bind:
        if text.startswith("unix:"):
            path = text.removeprefix("unix:")
            if not path:
                raise ValueError("unix: needs a socket path, e.g. unix:/run/bt-exec/api.sock")
            return cls(unix=path)
        host, sep, port = text.rpartition(":")
        if not sep or not port.isdigit() or not 0 <= int(port) <= 65535:
            raise ValueError(f"expected HOST:PORT (e.g. 127.0.0.1:8470, the default) or unix:PATH, not {text!r}")
        return cls(host=host.strip("[]") or "127.0.0.1", port=int(port))

    @property
    def loopback(self) -> bool:
        if self.unix is not None:
            return True
        if self.host == "localhost":
            return True
        try:
            return ipaddress.ip_address(self.host or "").is_loopback
        except ValueError:
            return False


def read_token(path: str | Path) -> str:
    """The API token from its file (as the signing key is kept): one line, at least 16 characters."""
    text = Path(path).read_text().strip()
    if len(text) < 16 or any(c.isspace() for c in text):
        raise ValueError(f"{path}: the API token must be one word of at least 16 characters")
    return text


class Bucket:
    """A token bucket: ``rate`` a second, up to ``burst`` at once."""

    def __init__(self, rate: float, burst: float) -> None:
        self.rate, self.burst, self.tokens, self.at = rate, burst, burst, time.monotonic()

    def take(self) -> bool:
        now = time.monotonic()
        self.tokens = min(self.burst, self.tokens + (now - self.at) * self.rate)
        self.at = now
        if self.tokens < 1.0:
            return False
        self.tokens -= 1.0
        return True


def number(body: dict[str, Any], field: str, where: str, lo: float, hi: float, required: bool = False) -> Any:
    if field not in body or body[field] is None:
        if required:
            raise BadField(f"{where}{field}", "required")
        return None
    v = body[field]
    if isinstance(v, bool) or not isinstance(v, (int, float)) or not math.isfinite(v) or not lo <= v <= hi:
        raise BadField(f"{where}{field}", f"must be a number from {lo:g} to {hi:g}, not {v!r}")
    return float(v)


def pause_for(body: dict[str, Any]) -> float | None:
    """A pause's ``for_s`` (its lease), None where the pause has none; a 400 naming the expected form."""
    unknown = set(body) - {"for_s", "holder", "wait_s"}
    if unknown:
        raise BadField(sorted(unknown)[0], "unknown field (a pause takes for_s, its lease in seconds, holder and "
                                           "wait_s)")
    lo, hi = PAUSE_FOR_S
    v = body.get("for_s")
    if v is not None and (isinstance(v, bool) or not isinstance(v, (int, float)) or not math.isfinite(v)
                          or not lo <= v <= hi):
        raise BadField("for_s", f"must be the pause's lease in seconds, a number from {lo:g} to {hi:g} (it resumes "
                                f"by itself then, unless paused again), or absent (held until resumed), not {v!r}")
    return None if v is None else float(v)


HOLDER = re.compile(r"[A-Za-z0-9_.-]{1,32}")


def holder(body: dict[str, Any]) -> str | None:
    """A pause's or a resume's ``holder`` (whose hold: executive.mission.pause_holds), None for the operator's."""
    v = body.get("holder")
    if v is not None and (not isinstance(v, str) or not HOLDER.fullmatch(v)):
        raise BadField("holder", f"must name whose hold it is in 1 to 32 letters, digits, '_', '.' or '-' (the "
                                 f"fleet's coordinator holds as 'fleet'), or be absent (the operator's), not {v!r}")
    return v


def resume_fields(body: dict[str, Any]) -> dict[str, Any]:
    """A resume's ``holder`` and ``all`` (every holder's hold ends, not only its own); a 400 naming the field."""
    unknown = set(body) - {"holder", "all", "wait_s"}
    if unknown:
        raise BadField(sorted(unknown)[0], "unknown field (a resume takes holder, all and wait_s)")
    every = body.get("all", False)
    if not isinstance(every, bool):
        raise BadField("all", f"must be true (every hold ends, whoever placed it) or false, not {every!r}")
    return {"holder": holder(body), "all_holds": every}


POI_FIELDS = ("lat", "lon", "alt", "hold_s", "photo", "name", "trigger_m", "in_run")


def parse_poi(body: Any, where: str = "") -> Poi:
    """A PoI from a request's JSON: lat, lon (required), alt, hold_s, photo, name, trigger_m (a survey's camera
    from there on: a photo every trigger_m metres, 0 stops it; MAV_CMD_DO_SET_CAM_TRIGG_DIST), in_run (the leg to it
    continues a survey's run, never lifted to a fleet vehicle's transit layer)."""
    if not isinstance(body, dict):
        raise BadField(where.rstrip(".") or "body", f"must be an object {{{', '.join(POI_FIELDS)}}}")
    unknown = set(body) - set(POI_FIELDS)
    if unknown:
        raise BadField(f"{where}{sorted(unknown)[0]}", f"unknown field (a PoI has {', '.join(POI_FIELDS)})")
    lat = number(body, "lat", where, -90, 90, required=True)
    lon = number(body, "lon", where, -180, 180, required=True)
    problem = check_poi_position(lat, lon)
    if problem:
        raise BadField(f"{where}lat", problem)
    alt = number(body, "alt", where, 1, 10000)
    hold = number(body, "hold_s", where, 0, 3600)
    photo = body.get("photo")
    if photo is not None and not isinstance(photo, bool):
        raise BadField(f"{where}photo", f"must be true or false, not {photo!r}")
    name = body.get("name")
    if name is not None and (not isinstance(name, str) or len(name) > 64):
        raise BadField(f"{where}name", "must be a string of at most 64 characters")
    trigger = number(body, "trigger_m", where, 0, 10000)
    in_run = body.get("in_run", False)
    if not isinstance(in_run, bool):
        raise BadField(f"{where}in_run", f"must be true or false, not {in_run!r}")
    return Poi(lat, lon, photo=photo, alt=alt, hold_s=hold, name=name, where="api", trigger_m=trigger,
               in_run=in_run)
