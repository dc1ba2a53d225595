"""What a careless or hostile command line gets before anything is opened (issue 31): simulator options without
--sim, connection strings that cannot be one, durations below zero. Each is exit 2 with what was expected, and
no link is opened."""

import pytest

from executive.cli.main import _parser, main
from tests.conftest import ROOT

SURVEY = str(ROOT / "missions" / "survey.yaml")

# A value for every simulator-only option of `bt-exec run`, each different from its default.
SIM_SAMPLES = {"--speedup": "20", "--sim-fault": "battery:10@5", "--sim-autopilot": "px4",
               "--sim-param": "BATT_FS_LOW_ACT=2", "--sim-home": "10,10,0", "--sim-trace": "t.jsonl",
               "--sim-args": "--prearm 4", "--sim-seed": "3", "--sim-clock": "stepped", "--sim-sysid": "3"}


@pytest.fixture
def no_link_opened(monkeypatch):
    """Any attempt to open a link (the mission's /dev/ttyAMA0 or --connect) fails the test."""
    from executive.mavlink import link

    def opened(*args, **kwargs):
        raise AssertionError("a link was opened")
    monkeypatch.setattr(link.MavlinkLink, "open", opened)
    monkeypatch.setattr(link.mavutil, "mavlink_connection", opened)


def _run_options() -> tuple[list, tuple]:
    run = _parser("run")._subparsers._group_actions[0].choices["run"]
    return run._actions, run.get_default("sim_only")


def test_every_simulator_option_is_declared_simulator_only():
    actions, sim_only = _run_options()
    named = {a.option_strings[0] for a in actions if a.option_strings
             and a.option_strings[0].startswith(("--sim-", "--speedup"))}
    assert {a.option_strings[0] for a in sim_only} == named == set(SIM_SAMPLES)


@pytest.mark.parametrize("option", list(SIM_SAMPLES))
def test_a_simulator_option_without_sim_is_exit_2_and_opens_nothing(option, capsys, no_link_opened):
    assert main(["run", SURVEY, option, SIM_SAMPLES[option]]) == 2
    assert f"bt-exec: {option} needs --sim" in capsys.readouterr().err


def test_the_issue_s_command_line_opens_nothing(capsys, no_link_opened):
    assert main([SURVEY, "--speedup", "20", "--sim-fault", "battery:10@5", "--sim-home", "10,10,0"]) == 2
    assert "bt-exec: --speedup needs --sim" in capsys.readouterr().err


@pytest.mark.parametrize("url", ["foo:bar:baz", "udpin:14550", "tcp:127.0.0.1:port", "udpout:1.2.3.4:70000",
                                 "tcp::5760", "/dev/serial/by-path/pci-0000:00:14.0-usb-0:2:1.0", ""])
@pytest.mark.parametrize("command", [["run", SURVEY], ["download"], ["setup-signing", "--remove"]])
def test_what_cannot_be_a_connection_is_exit_2_with_the_forms(url, command, capsys, no_link_opened):
    assert main([*command, "--connect", url]) == 2
    err = capsys.readouterr().err
    assert f"{url!r} cannot be a connection" in err and "tcp:HOST:PORT" in err and "udpin:HOST:PORT" in err, err


@pytest.mark.parametrize("url", ["/dev/ttyACM9", "udpin:0.0.0.0:14550", "udpin::14550", "tcp:localhost:5760",
                                 "udpout:10.0.0.2:14550", "udp:127.0.0.1:14550", "127.0.0.1:14550", "mcast:",
                                 "unix:/tmp/ap.sock", "COM3"])
def test_what_can_be_a_connection_is_taken(url):
    from executive.mavlink.link_config import url_problem
    assert url_problem(url) is None


def test_a_serial_device_not_there_yet_is_no_link_not_bad_input(tmp_path, capsys):
    missing = tmp_path / "ttyACM0"  # a Pixhawk still booting: it may appear; systemd restarts on 3
    assert main(["run", SURVEY, "--connect", str(missing)]) == 3
    assert "no link" in capsys.readouterr().out


def test_a_mission_file_s_connection_that_cannot_be_one_is_exit_2_at_its_line(tmp_path, capsys, no_link_opened):
    m = tmp_path / "m.yaml"
    m.write_text(f"name: x\ntree: {ROOT / 'trees' / 'survey.yaml'}\npois: [[-30.07, -51.12]]\n"
                 "parameters: {altitude_m: 20}\nconnection:\n  url: foo:bar:baz\n")
    for command in ("run", "check"):
        assert main([command, str(m)]) == 2
        assert f"{m}:6:8: url: 'foo:bar:baz' cannot be a connection: expected" in capsys.readouterr().err


@pytest.mark.parametrize("value", ["-1", "0", "nan", "inf", "soon"])
def test_a_time_limit_not_above_0_is_exit_2_before_the_simulator_starts(value, capsys, monkeypatch,
                                                                         no_link_opened):
    from executive.sim import process

    def started(*args, **kwargs):
        raise AssertionError("the simulator was started")
    monkeypatch.setattr(process.SimProcess, "__init__", started)
    assert main(["run", SURVEY, "--sim", "--time-limit", value]) == 2
    assert f"--time-limit: expected seconds, a number above 0, not {value!r}" in capsys.readouterr().err


@pytest.mark.parametrize("argv, said", [
    (["poi", "add", "--lat", "95", "--lon", "0"], "--lat: must be a number from -90 to 90, not 95.0"),
    (["poi", "add", "--lat", "0", "--lon", "-181"], "--lon: must be a number from -180 to 180, not -181.0"),
    (["poi", "add", "--lat", "-30", "--lon", "-51", "--alt", "0"], "--alt: must be a number from 1 to 10000"),
    (["poi", "add", "--lat", "-30", "--lon", "-51", "--hold", "nan"], "--hold: must be a number from 0 to 3600"),
    (["poi", "add", "--lat", "-30", "--lon", "-51", "--name", "x" * 65], "--name: must be a string of at most 64"),
    (["pause", "--wait", "-1"], "--wait: must be a number from 0 to 30, not -1.0"),
])
def test_a_bad_api_request_is_exit_2_with_no_api_running(argv, said, capsys):
    assert main([*argv, "--api", "http://127.0.0.1:9"]) == 2  # nobody there: checked before asking
    assert f"bt-exec: {said}" in capsys.readouterr().err


def test_a_campaign_folder_that_cannot_be_written_is_exit_2_before_any_flight(tmp_path, capsys, monkeypatch):
    from executive.campaign import engines

    def flown(*args, **kwargs):
        raise AssertionError("a flight was started")
    monkeypatch.setattr(engines.LocalPool, "run", flown)
    (tmp_path / "a-file").write_text("")  # a parent that is a file: refused for anyone, root too
    out = tmp_path / "a-file" / "campaign"
    assert main(["campaign", SURVEY, "--flights", "1", "-o", str(out)]) == 2
    assert f"bt-exec: -o {out}: cannot write the campaign there: Not a directory" in capsys.readouterr().err
