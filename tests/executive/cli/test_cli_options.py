"""Every command-line option is held to the same range as its mission-file key: a bad value is exit 2 with what
was expected, before anything starts or connects (issue 13: found hanging, ignored or as tracebacks)."""

import socket

import pytest

from executive.cli.main import main
from tests.conftest import ROOT

SURVEY = str(ROOT / "missions" / "survey.yaml")


@pytest.fixture
def silent_peer():
    """A UDP port nobody answers on; ``received()`` says whether anything arrived."""
    s = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
    s.bind(("127.0.0.1", 0))
    s.settimeout(0.3)

    def received() -> bool:
        try:
            s.recv(4096)
            return True
        except TimeoutError:
            return False
    yield f"udpout:127.0.0.1:{s.getsockname()[1]}", received
    s.close()


@pytest.mark.parametrize("argv, said", [
    (["--tick-hz", "0"], "--tick-hz: expected a number from 0.1 to 1000, not '0'"),
    (["--tick-hz", "-1"], "--tick-hz: expected a number from 0.1 to 1000"),
    (["--tick-hz", "100000"], "--tick-hz: expected a number from 0.1 to 1000"),
    (["--tick-hz", "nan"], "--tick-hz: expected a number"),
    (["--baud", "0"], "--baud: expected a whole number from 1 to 1.2e+07, not '0'"),
    (["--baud", "-5"], "--baud: expected a whole number"),
    (["--baud", "fast"], "--baud: expected a whole number"),
    (["--speed", "5"], "unrecognized arguments: --speed"),  # no abbreviation of --speedup
    (["--sim", "--speedup", "0"], "--speedup: speedup must be a number from 0.01 to 1000, not 0.0"),
    (["--sim", "--speedup", "-3"], "--speedup: speedup must be a number from 0.01 to 1000"),
    (["--sim", "--speedup", "nan"], "--speedup: speedup must be a number"),
    (["--sim", "--sim-home", "200,0,0"], "--sim-home: '200,0,0': expected a latitude from -90 to 90"),
    (["--sim", "--sim-home", "nowhere"], "--sim-home: 'nowhere': expected LAT,LON,ALT"),
])
def test_a_bad_run_option_is_exit_2_before_anything_starts(argv, said, capsys, silent_peer):
    url, received = silent_peer
    connect = [] if "--sim" in argv else ["--connect", url]
    assert main(["run", SURVEY, *connect, *argv]) == 2
    assert said in capsys.readouterr().err
    assert not received()


def test_a_log_that_cannot_be_written_is_exit_2_with_nothing_sent(capsys, silent_peer, tmp_path):
    url, received = silent_peer
    assert main(["run", SURVEY, "--connect", url, "--log", "/nonexistent/dir/x.jsonl"]) == 2
    assert "--log /nonexistent/dir/x.jsonl: no folder /nonexistent/dir" in capsys.readouterr().err
    (tmp_path / "a-file").write_text("")  # a parent that is a file: refused for anyone, root too
    assert main(["run", SURVEY, "--connect", url, "--tlog", str(tmp_path / "a-file" / "t.tlog")]) == 2
    assert f"--tlog {tmp_path}/a-file/t.tlog: no folder {tmp_path}/a-file" in capsys.readouterr().err
    for option in ("--log", "--tlog"):  # a folder named with a final / must exist: a typo makes no new folder
        missing = tmp_path / "no" / "such"
        assert main(["run", SURVEY, "--connect", url, option, f"{missing}/"]) == 2
        assert f"{option} {missing}/: no folder {missing}" in capsys.readouterr().err
        assert not (tmp_path / "no").exists()
    assert not received()


def test_a_download_that_cannot_be_written_is_refused_before_connecting(capsys, silent_peer):
    url, received = silent_peer
    assert main(["download", "--connect", url, "--connect-timeout", "5", "-o", "/nonexistent/x.waypoints"]) == 2
    assert "-o /nonexistent/x.waypoints: no folder /nonexistent" in capsys.readouterr().err
    assert not received()


@pytest.mark.parametrize("argv, said", [
    (["upload", SURVEY, "--timeout", "0"], "--timeout: expected a number from 0.05 to 600, not '0'"),
    (["upload", SURVEY, "--item-timeout", "-1"], "--item-timeout: expected a number from 0.01 to 600"),
    (["upload", SURVEY, "--retries", "-1"], "--retries: expected a whole number from 0 to 100"),
    (["upload", SURVEY, "--altitude", "0"], "--altitude: expected a number from 1 to 10000"),
    (["download", "-o", "x.plan", "--connect-timeout", "0"], "--connect-timeout: expected a number >= 0.1"),
    (["download", "-o", "x.plan", "--baud", "-5"], "--baud: expected a whole number from 1"),
    (["plan", SURVEY, "-o", "/nonexistent/x.plan"], "-o /nonexistent/x.plan: no folder /nonexistent"),
    (["render", SURVEY, "-o", "/nonexistent/x.svg"], "-o /nonexistent/x.svg: no folder /nonexistent"),
])
def test_a_bad_transfer_or_output_option_is_exit_2(argv, said, capsys, silent_peer):
    url, received = silent_peer
    connect = ["--connect", url] if argv[0] in ("upload", "download") else []
    assert main([*argv, *connect]) == 2
    assert said in capsys.readouterr().err
    assert not received()


@pytest.mark.parametrize("argv, said", [
    (["--listen", "udpin:127.0.0.1:99999"], "expected a port from 0 to 65535"),
    (["--speedup", "0"], "--speedup: expected a number from 0.01 to 1000"),
    (["--home", "0,400,0"], "expected a latitude from -90 to 90, a longitude from -180 to 180"),
    (["--pty-baud", "57600"], "--pty-baud 57600: expected a rate above 0, with --pty"),
    (["--pty", "--pty-baud", "0"], "--pty-baud 0: expected a rate above 0, with --pty"),
    (["--speed", "2"], "unrecognized arguments: --speed"),
])
def test_a_bad_sim_option_is_exit_2(argv, said, capsys):
    assert main(["sim", *argv, "--duration", "0"]) == 2
    assert said in capsys.readouterr().err
