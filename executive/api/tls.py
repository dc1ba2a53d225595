"""The onboard API over TLS (``bt-exec run --api HOST:PORT --api-cert CERT.pem --api-key KEY.pem``), and the
client's side of it: a certificate checked against a CA file or a pinned SHA-256 fingerprint.

Over a Wi-Fi or mesh radio a bearer token in plain HTTP is read by anyone listening: with a certificate the API is
HTTPS and its stream WSS. TLS 1.2 at least (RFC 8996 deprecates 1.0 and 1.1). Standard library only (``ssl``,
``hashlib``), as the client is: a self-signed certificate is made by ``bt-exec api-cert`` (with ``openssl``).

A private key is refused, as ssh refuses one, when anyone but its owner may read or write it.
"""

from __future__ import annotations

import hashlib
import os
import ssl
import stat
from pathlib import Path

MINIMUM_VERSION = ssl.TLSVersion.TLSv1_2


class TlsError(ValueError):
    """A certificate, key or fingerprint that cannot be used: the text names the file and what is wrong."""


def server_context(cert: str | Path, key: str | Path) -> ssl.SSLContext:
    """The API's TLS context from a PEM certificate (chain) and its private key, checked: both readable, the key
    its owner's only, and the key the certificate's (raises TlsError naming the file)."""
    for name, path in (("--api-cert", cert), ("--api-key", key)):
        try:
            Path(path).read_bytes()
        except OSError as exc:
            raise TlsError(f"{name} {path}: {exc.strerror or exc}") from None
    problem = key_permissions_problem(key)
    if problem:
        raise TlsError(f"--api-key {problem}")
    try:
        ssl.PEM_cert_to_DER_cert(Path(cert).read_text(errors="replace"))
    except ValueError:
        raise TlsError(f"--api-cert {cert}: not a PEM certificate (expected -----BEGIN CERTIFICATE-----)") from None
    context = ssl.SSLContext(ssl.PROTOCOL_TLS_SERVER)
    context.minimum_version = MINIMUM_VERSION
    try:
        context.load_cert_chain(str(cert), str(key), password=_no_passphrase)
    except _Encrypted:
        raise TlsError(f"--api-key {key}: the key is encrypted with a passphrase, which nobody is there to type "
                       f"on the aircraft: give it unencrypted (openssl pkey -in {key} -out NEW.pem), "
                       f"mode 0600") from None
    except ssl.SSLError as exc:
        if "KEY_VALUES_MISMATCH" in str(exc) or "key values mismatch" in str(exc):
            raise TlsError(f"--api-key {key} is not the key of the certificate {cert}") from None
        raise TlsError(f"--api-cert {cert} / --api-key {key}: not a PEM certificate and its private key "
                       f"({exc.reason or exc})") from None
    return context


class _Encrypted(Exception):
    pass


def _no_passphrase() -> bytes:
    """Asked for an encrypted key's passphrase: OpenSSL would otherwise prompt on a terminal a service has not."""
    raise _Encrypted


def key_permissions_problem(key: str | Path) -> str | None:
    """Why a private key file is not kept as ssh wants one kept (group or others may read or write it), or None."""
    mode = os.stat(key).st_mode
    if mode & (stat.S_IRWXG | stat.S_IRWXO):
        return (f"{key}: the private key may be read by others (mode {stat.S_IMODE(mode):04o}); as ssh, bt-exec "
                f"refuses it: chmod 600 {key}")
    return None


def fingerprint(der: bytes) -> str:
    """A DER certificate's SHA-256 fingerprint as ``sha256:AB:CD:...`` (as ``openssl x509 -fingerprint -sha256``)."""
    return "sha256:" + ":".join(f"{b:02X}" for b in hashlib.sha256(der).digest())


def certificate_fingerprint(cert: str | Path) -> str:
    """The fingerprint of the first certificate in a PEM file."""
    return fingerprint(ssl.PEM_cert_to_DER_cert(Path(cert).read_text()))


def parse_fingerprint(text: str) -> bytes:
    """The 32 bytes of a SHA-256 fingerprint given as ``sha256:AB:CD:...``, ``AB:CD:...`` or 64 hex digits."""
    given = text.strip()
    digits = given.removeprefix("sha256:").removeprefix("SHA256:").replace(":", "").replace(" ", "")
    try:
        raw = bytes.fromhex(digits)
    except ValueError:
        raw = b""
    if len(raw) != 32:
        raise TlsError(f"fingerprint {given!r}: expected a SHA-256 fingerprint, sha256:AB:CD:... (32 bytes) or 64 "
                       f"hex digits, as bt-exec api-cert prints it")
    return raw


def client_context(ca_file: str | Path | None, pinned: bool) -> ssl.SSLContext:
    """The client's context: verified against ``ca_file`` (or the system's CAs), hostname checked; when the
    certificate is pinned and no CA is given, neither (the pin is compared after the handshake, before a byte of
    the request is sent)."""
    if ca_file is not None:
        try:
            context = ssl.create_default_context(cafile=str(ca_file))
        except (OSError, ssl.SSLError) as exc:
            raise TlsError(f"CA file {ca_file}: {getattr(exc, 'strerror', None) or exc}") from None
    elif pinned:
        context = ssl.SSLContext(ssl.PROTOCOL_TLS_CLIENT)
        context.check_hostname = False
        context.verify_mode = ssl.CERT_NONE
    else:
        context = ssl.create_default_context()
    context.minimum_version = MINIMUM_VERSION
    return context


def serving_context(api: str | None, cert: str | Path | None, key: str | Path | None) -> ssl.SSLContext | None:
    """The TLS context that ``--api API --api-cert CERT --api-key KEY`` serve with (None without either), checked
    before anything connects: raises TlsError (a ValueError) saying what cannot be served."""
    if not cert and not key:
        return None
    if not cert or not key:
        raise TlsError("--api-cert needs --api-key (the certificate's private key)" if cert else
                       "--api-key needs --api-cert (the certificate it is the key of)")
    if not api:
        raise TlsError("--api-cert and --api-key need --api HOST:PORT")
    if api.startswith("unix:"):
        raise TlsError(f"--api {api}: TLS is for an API on the network; a unix socket is kept by its file's "
                       f"permissions")
    return server_context(cert, key)
