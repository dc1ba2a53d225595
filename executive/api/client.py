"""A client of the onboard API for scripts on the companion computer (and ``bt-exec poi|pause|resume|abort|input``).

Standard library only, so a camera manager or a detector needs nothing but bt-exec to talk to it::

    from executive.api.client import ApiClient
    api = ApiClient("http://127.0.0.1:8470", token_file="/etc/bt-exec/api.token")
    # over a network, TLS: ApiClient("https://10.0.0.11:8470", token_file=..., fingerprint="sha256:AB:CD:...")
    answer = api.add_poi(-30.0712, -51.1195, alt=25, name="smoke")
    if answer.accepted: ...
    print(api.state()["progress"])
"""

from __future__ import annotations

import hashlib
import http.client
import json
import socket
import ssl
import urllib.parse
from dataclasses import dataclass
from pathlib import Path
from typing import Any


@dataclass(frozen=True)
class Answer:
    """The API's answer to a write: ``verdict`` accepted, refused or pending, and the reason."""

    status: int
    verdict: str
    reason: str
    body: dict[str, Any]

    @property
    def accepted(self) -> bool:
        return self.verdict == "accepted"


class ApiError(Exception):
    """The API could not be reached, or answered with an error (400 bad field, 401, 429, ...)."""

    def __init__(self, message: str, status: int | None = None, body: dict[str, Any] | None = None) -> None:
        super().__init__(message)
        self.status = status
        self.body = body or {}


class _UnixConnection(http.client.HTTPConnection):
    def __init__(self, path: str, timeout: float) -> None:
        super().__init__("localhost", timeout=timeout)
        self._path = path

    def connect(self) -> None:
        self.sock = socket.socket(socket.AF_UNIX, socket.SOCK_STREAM)
        self.sock.settimeout(self.timeout)
        self.sock.connect(self._path)


class _VerifiedConnection(http.client.HTTPSConnection):
    """HTTPS whose certificate is checked (by the context: a CA; and here: the pinned SHA-256 of its DER form)
    in ``connect``, before ``request`` sends a byte of the request and its token."""

    def __init__(self, host: str, port: int, timeout: float, context: ssl.SSLContext, pin: bytes | None,
                 ca_file: str | None) -> None:
        super().__init__(host, port, timeout=timeout, context=context)
        self._pin, self._ca_file = pin, ca_file

    def connect(self) -> None:
        where = f"{self.host}:{self.port}"
        try:
            super().connect()
        except ssl.SSLCertVerificationError as exc:
            seen = _seen_fingerprint(self.host, self.port, self.timeout)
            expected = f"a certificate signed by the CA in {self._ca_file}" if self._ca_file else \
                "a certificate signed by a CA this system trusts (give --api-ca FILE or --api-fingerprint FP)"
            raise ApiError(f"the API at {where} is not who it should be: expected {expected}; seen {seen} "
                           f"({exc.verify_message}); nothing was sent") from None
        except ssl.SSLError as exc:
            raise ApiError(f"no TLS with the API at {where}: {exc.reason or exc} (is it served with --api-cert? "
                           f"an http:// API is not https://)") from None
        if self._pin is not None:
            assert isinstance(self.sock, ssl.SSLSocket)
            der = self.sock.getpeercert(binary_form=True) or b""
            if hashlib.sha256(der).digest() != self._pin:
                from executive.api.tls import fingerprint
                self.sock.close()
                raise ApiError(f"the API at {where} is not who it should be: expected the certificate "
                               f"{_format(self._pin)}; seen {fingerprint(der)}; nothing was sent")


def _format(digest: bytes) -> str:
    return "sha256:" + ":".join(f"{b:02X}" for b in digest)


def _seen_fingerprint(host: str, port: int, timeout: float | None) -> str:
    """The fingerprint of the certificate a server shows (a second handshake, unverified, that sends nothing)."""
    from executive.api.tls import fingerprint
    try:
        pem = ssl.get_server_certificate((host, port), timeout=timeout or 10.0)
    except (OSError, ssl.SSLError):
        return "a certificate that could not be read again"
    return f"the certificate {fingerprint(ssl.PEM_cert_to_DER_cert(pem))}"


class ApiClient:
    """``url``: ``http://HOST:PORT``, ``https://HOST:PORT`` or ``unix:/path``; the token (writes need it) as text
    or from its file. An ``https://`` API's certificate is verified against ``ca_file`` (the hostname too), or
    pinned by its SHA-256 ``fingerprint`` (``sha256:AB:CD:...`` or hex; the hostname is then not checked), or
    else against the system's CAs; the token is sent only once it is verified."""

    def __init__(self, url: str, token: str | None = None, token_file: str | Path | None = None,
                 timeout_s: float = 40.0, ca_file: str | Path | None = None, fingerprint: str | None = None) -> None:
        self.url = url.rstrip("/")
        self.token = token if token is not None else (
            Path(token_file).read_text().strip() if token_file is not None else None)
        self.timeout_s = timeout_s
        self.ca_file = str(ca_file) if ca_file is not None else None
        self._context: ssl.SSLContext | None = None
        self._pin: bytes | None = None
        if self.url.startswith("https://"):
            from executive.api.tls import client_context, parse_fingerprint
            self._pin = parse_fingerprint(fingerprint) if fingerprint is not None else None  # TlsError: ValueError
            self._context = client_context(ca_file, self._pin is not None)
        elif ca_file is not None or fingerprint is not None:
            raise ValueError(f"a CA file or a fingerprint verifies an https:// API, not {self.url}")

    # -- reads ---------------------------------------------------------------
    def state(self) -> Any:
        """Everything: telemetry, progress, emergency, tree, inputs (GET /api/v1/state)."""
        return self._call("GET", "state")

    def telemetry(self) -> Any:
        return self._call("GET", "telemetry")

    def mission(self) -> Any:
        return self._call("GET", "mission")

    def tree(self) -> Any:
        return self._call("GET", "tree")

    def view(self) -> Any:
        """What does not change in a flight: the tree's nodes, the fence, the thresholds and altitude_m."""
        return self._call("GET", "view")

    def request(self, request_id: int) -> Any:
        return self._call("GET", f"requests/{request_id}")

    def requests(self) -> Any:
        """The requests received lately, answered or not, oldest first (GET /api/v1/requests)."""
        return self._call("GET", "requests")

    # -- writes --------------------------------------------------------------
    def add_pois(self, pois: list[dict[str, Any]], wait_s: float | None = None, ordered: bool = False) -> Answer:
        """``ordered``: flown in this order, one after the other, after the PoIs the mission has left (a survey's
        transects, their camera triggers with them: ``trigger_m``)."""
        return self._write("POST", "pois", {"pois": pois, **({"ordered": True} if ordered else {})}, wait_s)

    def add_poi(self, lat: float, lon: float, alt: float | None = None, hold_s: float | None = None,
                photo: bool | None = None, name: str | None = None, wait_s: float | None = None) -> Answer:
        poi = {k: v for k, v in dict(lat=lat, lon=lon, alt=alt, hold_s=hold_s, photo=photo, name=name).items()
               if v is not None}
        return self.add_pois([poi], wait_s)

    def skip(self, poi: int, wait_s: float | None = None) -> Answer:
        return self._write("POST", f"pois/{poi}/skip", {}, wait_s)

    def pause(self, wait_s: float | None = None, for_s: float | None = None, holder: str | None = None) -> Answer:
        """``for_s``: the pause's lease; it resumes by itself that long after, unless paused again. ``holder``:
        whose hold it is (None: the operator's); the vehicle goes on when every holder's hold has ended."""
        body = {k: v for k, v in (("for_s", for_s), ("holder", holder)) if v is not None}
        return self._write("POST", "pause", body, wait_s)

    def resume(self, wait_s: float | None = None, holder: str | None = None, every: bool = False) -> Answer:
        """Ends ``holder``'s hold (None: the operator's); ``every``: every holder's. Another's hold left: still
        paused, and the answer says whose."""
        body: dict[str, Any] = {k: v for k, v in (("holder", holder), ("all", every or None)) if v is not None}
        return self._write("POST", "resume", body, wait_s)

    def abort(self, action: str = "rtl", wait_s: float | None = None) -> Answer:
        return self._write("POST", "abort", {"action": action}, wait_s)

    def set_input(self, name: str, value: Any, wait_s: float | None = None) -> Answer:
        return self._write("PUT", f"inputs/{urllib.parse.quote(name)}", {"value": value}, wait_s)

    # -- the wire ------------------------------------------------------------
    def _write(self, method: str, path: str, body: dict[str, Any], wait_s: float | None) -> Answer:
        if wait_s is not None:
            body = dict(body, wait_s=wait_s)
        status, answer = self._send(method, path, body)
        if status in (200, 202, 409):
            return Answer(status, str(answer.get("verdict")), str(answer.get("reason", "")), answer)
        raise ApiError(f"{method} {path}: {status} {answer.get('error', answer)}", status, answer)

    def _call(self, method: str, path: str) -> Any:
        status, answer = self._send(method, path, None)
        if status != 200:
            raise ApiError(f"{method} {path}: {status} {answer.get('error', answer)}", status, answer)
        return answer

    @property
    def _plain_hint(self) -> str:
        return " (an API served with --api-cert is https://)" if self.url.startswith("http://") else ""

    def _send(self, method: str, path: str, body: dict[str, Any] | None) -> tuple[int, Any]:
        headers = {"Content-Type": "application/json"}
        if self.token:
            headers["Authorization"] = f"Bearer {self.token}"
        conn: http.client.HTTPConnection
        if self.url.startswith("unix:"):
            conn = _UnixConnection(self.url.removeprefix("unix:"), self.timeout_s)
        elif self._context is not None:
            parsed = urllib.parse.urlsplit(self.url)
            conn = _VerifiedConnection(parsed.hostname or "127.0.0.1", parsed.port or 443, self.timeout_s,
                                       self._context, self._pin, self.ca_file)
        else:
            parsed = urllib.parse.urlsplit(self.url if "//" in self.url else f"http://{self.url}")
            conn = http.client.HTTPConnection(parsed.hostname or "127.0.0.1", parsed.port or 80,
                                              timeout=self.timeout_s)
        try:
            conn.request(method, f"/api/v1/{path}", body=json.dumps(body) if body is not None else None,
                         headers=headers)
            response = conn.getresponse()
            raw = response.read()
        except (http.client.RemoteDisconnected, ConnectionResetError) as exc:
            raise ApiError(f"no HTTP answer from {self.url}: {exc}{self._plain_hint}") from None
        except OSError as exc:
            raise ApiError(f"no onboard API at {self.url}: {exc} (is bt-exec running with --api?)") from None
        except http.client.HTTPException as exc:  # an answer that is no HTTP: a TLS port asked in plain http
            raise ApiError(f"no HTTP answer from {self.url}: {type(exc).__name__} {exc}{self._plain_hint}") from None
        finally:
            conn.close()
        try:
            return response.status, json.loads(raw) if raw else {}
        except ValueError:
            return response.status, {"error": raw.decode(errors="replace")[:200]}
