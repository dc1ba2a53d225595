"""bt-exec api-cert CERT.pem KEY.pem: a self-signed certificate and key for the onboard API over TLS, and the
fingerprint a client (``--api-fingerprint``, a fleet file's ``fingerprint:``) pins it by.

Made by ``openssl`` (on every Debian and Raspberry Pi OS install; the standard library makes no keys): an
ECDSA P-256 key, kept 0600 from its first byte, and a certificate naming each ``--host`` (a DNS name or an IP
address) and loopback.
"""

from __future__ import annotations

import argparse
import ipaddress
import os
import shutil
import subprocess
import sys
from pathlib import Path
from typing import Any

from executive.cli.options import verbosity
from executive.tree.outcome import EXIT_ABORTED, EXIT_BAD_INPUT, EXIT_COMPLETED

NAME = "api-cert"


def add_parser(sub: Any) -> argparse.ArgumentParser:
    p: argparse.ArgumentParser = sub.add_parser(
        NAME, help="make a self-signed certificate and key for the onboard API over TLS, and print its fingerprint",
        allow_abbrev=False)
    p.add_argument("cert", metavar="CERT.pem", help="the certificate to write (for --api-cert)")
    p.add_argument("key", metavar="KEY.pem", help="its private key to write, mode 0600 (for --api-key)")
    p.add_argument("--host", action="append", default=[], metavar="NAME|IP",
                   help="a name or address clients reach the API by (repeat; 127.0.0.1 and localhost always)")
    p.add_argument("--days", type=int, default=3650, help="how long it is valid [%(default)s]")
    verbosity(p)
    return p


def subject_names(hosts: list[str]) -> list[str]:
    """``subjectAltName`` entries for ``hosts`` and loopback: ``IP:10.0.0.11``, ``DNS:alpha.local``."""
    names: list[str] = []
    for host in [*hosts, "127.0.0.1", "localhost"]:
        try:
            entry = f"IP:{ipaddress.ip_address(host.strip('[]'))}"
        except ValueError:
            entry = f"DNS:{host}"
        if entry not in names:
            names.append(entry)
    return names


def run(args: argparse.Namespace) -> int:
    from executive.api.tls import certificate_fingerprint
    problem = next((f"{path} exists: bt-exec api-cert never overwrites a certificate or key"
                    for path in (args.cert, args.key) if Path(path).exists()), None)
    if args.days < 1:
        problem = f"--days {args.days}: expected a number of days, 1 or more"
    bad = next((h for h in args.host if not h or any(c.isspace() or c in ",/" for c in h)), None)
    if bad is not None:
        problem = f"--host {bad!r}: expected a DNS name or an IP address"
    openssl = shutil.which("openssl")
    if problem is None and openssl is None:
        problem = "no openssl program to make the key with (Debian: apt install openssl)"
    if problem:
        print(f"bt-exec api-cert: {problem}", file=sys.stderr)
        return EXIT_BAD_INPUT
    names = subject_names(args.host)
    common = args.host[0] if args.host else "bt-exec"
    os.close(os.open(args.key, os.O_WRONLY | os.O_CREAT | os.O_EXCL, 0o600))  # openssl writes into it, mode kept
    done = subprocess.run(
        [str(openssl), "req", "-x509", "-newkey", "ec", "-pkeyopt", "ec_paramgen_curve:prime256v1", "-nodes",
         "-sha256", "-days", str(args.days), "-keyout", args.key, "-out", args.cert, "-subj", f"/CN={common}",
         "-addext", f"subjectAltName={','.join(names)}", "-addext", "basicConstraints=critical,CA:FALSE"],
        capture_output=True, text=True)
    if done.returncode != 0:
        Path(args.key).unlink(missing_ok=True)
        print(f"bt-exec api-cert: openssl failed: {done.stderr.strip()[-500:]}", file=sys.stderr)
        return EXIT_ABORTED
    os.chmod(args.key, 0o600)
    fp = certificate_fingerprint(args.cert)
    print(f"wrote {args.cert} (CN={common}; {', '.join(names)}; {args.days} days) and {args.key} (mode 0600)")
    print(f"fingerprint: {fp}")
    print(f"  serve:  bt-exec run MISSION --api 0.0.0.0:8470 --api-token TOKEN --api-cert {args.cert} "
          f"--api-key {args.key}")
    print(f"  client: bt-exec pause --api https://{common}:8470 --api-token TOKEN --api-fingerprint {fp}")
    print(f'  fleet file: fingerprint: "{fp}"')
    return EXIT_COMPLETED
