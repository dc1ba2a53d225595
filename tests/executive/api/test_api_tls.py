"""The onboard API over TLS (executive.api.tls), on loopback with certificates made in the test (trustme): HTTPS
served; the client verifies against a CA or a pinned fingerprint, and a wrong one is refused before a byte of the
request (and its token) is sent; `run`'s --api-cert / --api-key checked before anything connects; `api-cert`."""

from __future__ import annotations

import json
import logging
import os
import ssl

import pytest

pytest.importorskip("aiohttp")
trustme = pytest.importorskip("trustme")

from executive.api.client import ApiClient, ApiError  # noqa: E402
from executive.api.fields import Bind  # noqa: E402
from executive.api.server import ApiServer  # noqa: E402
from executive.api.state import FlightState  # noqa: E402
from executive.api.tls import (  # noqa: E402
    TlsError,
    certificate_fingerprint,
    fingerprint,
    parse_fingerprint,
    server_context,
)
from executive.cli.main import main  # noqa: E402
from executive.tree.requests import RequestInbox  # noqa: E402
from tests.conftest import ROOT  # noqa: E402
from tests.executive.api.test_api import TOKEN, _root, _Tree  # noqa: E402
from tests.fakes import flying  # noqa: E402

SURVEY = str(ROOT / "missions" / "survey.yaml")


@pytest.fixture
def pki(tmp_path):
    """A CA, the API's certificate from it (for 127.0.0.1 and localhost) and its key (0600), and another CA."""
    ca = trustme.CA()
    leaf = ca.issue_cert("127.0.0.1", "localhost")
    files = {name: tmp_path / f"{name}.pem" for name in ("ca", "cert", "key", "other_ca")}
    ca.cert_pem.write_to_path(str(files["ca"]))
    leaf.cert_chain_pems[0].write_to_path(str(files["cert"]))
    leaf.private_key_pem.write_to_path(str(files["key"]))
    os.chmod(files["key"], 0o600)
    trustme.CA().cert_pem.write_to_path(str(files["other_ca"]))
    files["fingerprint"] = fingerprint(ssl.PEM_cert_to_DER_cert(leaf.cert_chain_pems[0].bytes().decode()))
    return files


@pytest.fixture
def served(pki):
    state = FlightState("survey", {})
    state.update(_root(), flying(), {})
    inbox = RequestInbox()
    server = ApiServer(state, inbox, Bind.parse("127.0.0.1:0"), TOKEN, tls=server_context(pki["cert"], pki["key"]))
    url = server.start()
    tree = _Tree(inbox)
    yield server, url, tree
    tree.stop()
    server.stop()


def test_served_over_https_a_client_with_the_ca_reads_and_writes(pki, served):
    _server, url, tree = served
    assert url.startswith("https://127.0.0.1:")
    api = ApiClient(url, token=TOKEN, ca_file=pki["ca"])
    assert api.telemetry()["mode"] == "AUTO"
    assert api.pause().accepted and tree.seen[-1].kind.value == "pause"
    # The hostname is checked with a CA: localhost is in the certificate too.
    assert ApiClient(url.replace("127.0.0.1", "localhost"), token=TOKEN, ca_file=pki["ca"]).mission() is not None


def test_the_stream_is_served_over_wss(pki, served):
    import asyncio

    import aiohttp
    _, url, _ = served
    context = ssl.create_default_context(cafile=str(pki["ca"]))

    async def first_message():
        async with aiohttp.ClientSession() as session:
            ws_url = url.replace("https://", "wss://") + f"/api/v1/stream?token={TOKEN}"
            async with session.ws_connect(ws_url, ssl=context) as ws:
                return json.loads((await ws.receive(timeout=5)).data)

    first = asyncio.run(first_message())
    assert first["type"] == "state" and first["state"]["mission"] == "survey"


def test_a_pinned_fingerprint_is_taken_in_either_spelling(pki, served):
    _, url, _ = served
    fp = pki["fingerprint"]
    assert fp == certificate_fingerprint(pki["cert"])
    assert ApiClient(url, token=TOKEN, fingerprint=fp).pause().accepted
    bare = fp.removeprefix("sha256:").replace(":", "").lower()
    assert ApiClient(url, token=TOKEN, fingerprint=bare).pause().accepted


@pytest.mark.parametrize("how", ["other CA", "fingerprint", "system CAs"])
def test_a_wrong_ca_or_fingerprint_is_refused_and_no_token_is_sent(pki, served, how):
    server, url, tree = served
    wrong = "sha256:" + ":".join(["AB"] * 32)
    kwargs = {"other CA": {"ca_file": pki["other_ca"]}, "fingerprint": {"fingerprint": wrong},
              "system CAs": {}}[how]
    before = server.requests_served
    with pytest.raises(ApiError) as refused:
        ApiClient(url, token=TOKEN, **kwargs).pause()
    text = str(refused.value)
    assert refused.value.status is None and "is not who it should be" in text and "nothing was sent" in text
    assert f"seen the certificate {pki['fingerprint']}" in text or f"seen {pki['fingerprint']}" in text
    expected = {"other CA": f"expected a certificate signed by the CA in {pki['other_ca']}",
                "fingerprint": f"expected the certificate {wrong}",
                "system CAs": "expected a certificate signed by a CA this system trusts"}[how]
    assert expected in text
    assert server.requests_served == before and tree.seen == []  # no request reached the API


def test_a_plain_http_client_against_the_tls_port_fails_cleanly(served):
    server, url, tree = served
    with pytest.raises(ApiError) as failed:
        ApiClient(url.replace("https://", "http://"), token=TOKEN).pause()
    assert failed.value.status is None and "(an API served with --api-cert is https://)" in str(failed.value)
    assert tree.seen == [] and server.requests_served == 0


def test_the_cli_commands_verify_with_api_ca_or_api_fingerprint(pki, served, tmp_path, capsys):
    _, url, tree = served
    token = tmp_path / "token"
    token.write_text(TOKEN + "\n")
    common = ["--api", url, "--api-token", str(token)]
    assert main(["poi", "add", "--lat", "-30.07", "--lon", "-51.11", *common, "--api-ca", str(pki["ca"])]) == 0
    assert main(["pause", *common, "--api-fingerprint", pki["fingerprint"]]) == 0
    assert len(tree.seen) == 2
    capsys.readouterr()
    assert main(["resume", *common, "--api-ca", str(pki["other_ca"])]) == 3
    assert "is not who it should be" in capsys.readouterr().err and len(tree.seen) == 2
    assert main(["resume", *common, "--api-fingerprint", "sha256:12:34"]) == 2
    assert "expected a SHA-256 fingerprint" in capsys.readouterr().err
    assert main(["resume", "--api", "http://127.0.0.1:9", "--api-fingerprint", pki["fingerprint"]]) == 2
    assert "verifies an https:// API" in capsys.readouterr().err


def test_fingerprints_are_parsed_or_refused_naming_the_form():
    digest = bytes(range(32))
    assert parse_fingerprint("sha256:" + ":".join(f"{b:02x}" for b in digest)) == digest
    assert parse_fingerprint(digest.hex().upper()) == digest
    for bad in ("", "sha256:zz", digest.hex()[:-2], "md5:" + digest.hex()):
        with pytest.raises(TlsError, match="expected a SHA-256 fingerprint"):
            parse_fingerprint(bad)


def test_run_refuses_bad_tls_options_before_anything_connects(pki, tmp_path, capsys, monkeypatch):
    from executive.mavlink import link

    def opened(*args, **kwargs):
        raise AssertionError("a link was opened")
    monkeypatch.setattr(link.MavlinkLink, "open", opened)
    monkeypatch.setattr(link.mavutil, "mavlink_connection", opened)
    other_key = tmp_path / "other.key"
    trustme.CA().issue_cert("x").private_key_pem.write_to_path(str(other_key))
    os.chmod(other_key, 0o600)
    loose = tmp_path / "loose.key"
    loose.write_bytes(pki["key"].read_bytes())
    os.chmod(loose, 0o644)
    encrypted = tmp_path / "encrypted.key"
    from cryptography.hazmat.primitives import serialization
    private = serialization.load_pem_private_key(pki["key"].read_bytes(), None)
    encrypted.write_bytes(private.private_bytes(serialization.Encoding.PEM, serialization.PrivateFormat.PKCS8,
                                                serialization.BestAvailableEncryption(b"secret")))
    os.chmod(encrypted, 0o600)
    api = ["--api", "127.0.0.1:0"]
    cases = [
        ([*api, "--api-cert", str(pki["cert"]), "--api-key", str(encrypted)],
         "the key is encrypted with a passphrase, which nobody is there to type"),
        ([*api, "--api-cert", str(pki["cert"])], "--api-cert needs --api-key"),
        ([*api, "--api-key", str(pki["key"])], "--api-key needs --api-cert"),
        (["--api-cert", str(pki["cert"]), "--api-key", str(pki["key"])], "--api-cert and --api-key need --api"),
        ([*api, "--api-cert", str(tmp_path / "none.pem"), "--api-key", str(pki["key"])],
         f"--api-cert {tmp_path / 'none.pem'}: No such file or directory"),
        ([*api, "--api-cert", str(pki["cert"]), "--api-key", str(other_key)],
         f"--api-key {other_key} is not the key of the certificate {pki['cert']}"),
        ([*api, "--api-cert", str(pki["key"]), "--api-key", str(pki["key"])], "not a PEM certificate"),
        ([*api, "--api-cert", str(pki["cert"]), "--api-key", str(loose)],
         f"the private key may be read by others (mode 0644); as ssh, bt-exec refuses it: chmod 600 {loose}"),
        (["--api", f"unix:{tmp_path / 'api.sock'}", "--api-cert", str(pki["cert"]), "--api-key", str(pki["key"])],
         "a unix socket is kept by its file's permissions"),
    ]
    for argv, said in cases:
        assert main(["run", SURVEY, *argv]) == 2, argv
        assert said in capsys.readouterr().err, argv


def test_listening_beyond_loopback_without_tls_warns_that_the_token_crosses_in_clear(caplog):
    server = ApiServer(FlightState("survey", {}), RequestInbox(), Bind.parse("0.0.0.0:0"), TOKEN)
    with caplog.at_level(logging.WARNING, logger="bt_exec.api"):
        server.start()
        server.stop()
    assert any("without TLS: its token crosses the network in clear" in r.getMessage() for r in caplog.records)


def test_api_cert_makes_a_certificate_and_key_a_client_pins(tmp_path, capsys):
    if not __import__("shutil").which("openssl"):
        pytest.skip("no openssl program")
    cert, key = tmp_path / "api.pem", tmp_path / "api.key"
    assert main(["api-cert", str(cert), str(key), "--host", "10.0.0.11", "--host", "alpha.local"]) == 0
    out = capsys.readouterr().out
    fp = certificate_fingerprint(cert)
    assert f"fingerprint: {fp}" in out and f'fingerprint: "{fp}"' in out
    assert "IP:10.0.0.11, DNS:alpha.local, IP:127.0.0.1, DNS:localhost" in out
    assert os.stat(key).st_mode & 0o777 == 0o600
    assert main(["api-cert", str(cert), str(key)]) == 2  # never overwritten
    assert "exists" in capsys.readouterr().err
    server = ApiServer(FlightState("survey", {}), RequestInbox(), Bind.parse("127.0.0.1:0"), TOKEN,
                       tls=server_context(cert, key))
    url = server.start()
    try:
        assert ApiClient(url, token=TOKEN, fingerprint=fp).mission() is not None
        assert ApiClient(url, token=TOKEN, ca_file=cert).mission() is not None  # the certificate as its own CA
    finally:
        server.stop()


def test_bt_exec_view_serves_a_replay_over_https(pki, tmp_path):
    import re
    import subprocess
    import sys

    from tests.executive.api.test_live_view_data import _log
    proc = subprocess.Popen([sys.executable, "-m", "executive.cli", "view", str(_log(tmp_path)), "--api",
                             "127.0.0.1:0", "--api-cert", str(pki["cert"]), "--api-key", str(pki["key"])],
                            cwd=ROOT, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    try:
        assert proc.stdout is not None
        line = proc.stdout.readline()
        m = re.search(r"at (https://127\.0\.0\.1:\d+)/", line)
        assert m, (line, proc.stderr.read() if proc.poll() is not None and proc.stderr else "")
        assert ApiClient(m.group(1), ca_file=pki["ca"])._call("GET", "view")["mode"] == "replay"
    finally:
        proc.terminate()
        proc.wait(10)
    assert main(["view", str(_log(tmp_path)), "--api-key", str(pki["key"])]) == 2
