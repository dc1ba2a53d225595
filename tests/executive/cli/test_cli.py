"""The CLI's own promises: what it imports, and the simulator's parser only for `bt-exec sim`."""

import subprocess
import sys

import pytest

from tests.conftest import ROOT

PROBE = """
import sys
from executive.cli.main import main
code = main(sys.argv[1:])
print("SIM-MODULES", sorted(m for m in sys.modules if m.startswith("executive.sim")))
raise SystemExit(code)
"""


def _run(*args):
    return subprocess.run([sys.executable, "-c", PROBE, *args], capture_output=True, text=True, timeout=60, cwd=ROOT)


def test_check_and_run_do_not_import_the_simulator():
    proc = _run("check", "missions/survey.yaml")
    assert proc.returncode == 0, proc.stderr
    assert "SIM-MODULES []" in proc.stdout


def test_sim_help_comes_from_the_simulator():
    proc = subprocess.run([sys.executable, "-m", "executive.cli", "sim", "--help"], capture_output=True, text=True,
                          timeout=60, cwd=ROOT)
    assert proc.returncode == 0
    assert "--listen" in proc.stdout and "outage:D@T" in proc.stdout


def test_a_bad_sim_argument_is_exit_2():
    proc = subprocess.run([sys.executable, "-m", "executive.cli", "sim", "--fault", "loss:0.1@5", "--duration", "0"],
                          capture_output=True, text=True, timeout=60, cwd=ROOT)
    assert proc.returncode == 2 and "takes no @T" in proc.stderr


def test_check_loads_neither_the_link_nor_numpy_nor_the_simulator_nor_the_renderer():
    """Start-up on the aircraft pays only for what a command needs (issue 12: check within 1.3x of the imports)."""
    code = ("import sys, executive.cli.main; executive.cli.main.main(['check', 'missions/survey.yaml']); "
            "print(sorted(m for m in ('numpy', 'pyproj', 'pymavlink.mavutil', 'executive.mavlink.link', "
            "'executive.sim', 'graphviz', 'matplotlib', 'executive.review.report', 'executive.review.render') "
            "if m in sys.modules))")
    proc = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, cwd=ROOT, timeout=60)
    assert proc.returncode == 0, proc.stderr
    assert proc.stdout.strip().splitlines()[-1] == "[]"


@pytest.mark.slow
def test_a_flight_loads_neither_numpy_nor_pyproj():
    """Route planning runs in its worker process, and mavutil's mavexpression (numpy) is put off: a flight's
    process stays near the import floor (issue 12: peak RSS within 1.2x)."""
    code = ("import sys, executive.cli.main; code = executive.cli.main.main(['run', 'missions/survey.yaml', '--sim', "
            "'--speedup', '50', '-q']); "
            "print(code, sorted(m for m in ('numpy', 'pyproj', 'pymavlink.mavextra', 'pymavlink.dialects.v20.all', "
            "'pymavlink.dialects.v10.all') if m in sys.modules and vars(sys.modules[m]).get('__file__')))")
    proc = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, cwd=ROOT, timeout=120)
    assert proc.returncode == 0, proc.stderr
    assert proc.stdout.strip().splitlines()[-1] == "0 []"


def test_mavutil_still_evaluates_conditions_once_asked():
    """The put-off mavexpression is imported the first time it is used."""
    code = ("import sys; from executive.cli.main import defer_unused_imports; defer_unused_imports(); "
            "from executive.mavlink.mavutil_v2 import mavutil; print('pymavlink.mavextra' in sys.modules); "
            "print(mavutil.evaluate_condition('HEARTBEAT.type == 2', {'HEARTBEAT': type('H', (), {'type': 2})()}))")
    proc = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, cwd=ROOT, timeout=60)
    assert proc.returncode == 0, proc.stderr
    assert proc.stdout.split() == ["False", "True"]


PROBE_MODULES = """
import sys
from executive.cli.main import main
code = main(sys.argv[1:])
print("CLI-MODULES", sorted(m for m in sys.modules if m.startswith("executive.cli.")))
raise SystemExit(code)
"""


def test_a_command_imports_only_its_own_module_of_the_cli():
    proc = subprocess.run([sys.executable, "-c", PROBE_MODULES, "check", "missions/survey.yaml"], capture_output=True,
                          text=True, timeout=60, cwd=ROOT)
    assert proc.returncode == 0, proc.stderr
    loaded = eval(proc.stdout.split("CLI-MODULES", 1)[1])
    for other in ("run", "campaign", "upload", "download", "report", "view", "replay", "render"):
        assert f"executive.cli.{other}" not in loaded, loaded
    assert "executive.cli.check" in loaded


def test_the_command_list_gives_each_command_its_own_help_line():
    import argparse

    from executive.cli import control
    from executive.cli.main import COMMAND_MODULES, CONTROL, command_module
    for name, (_, line) in COMMAND_MODULES.items():
        sub = argparse.ArgumentParser().add_subparsers()
        command_module(name).add_parser(sub)
        (choice,) = sub._choices_actions
        assert (choice.dest, choice.help) == (name, line)
    assert {c.NAME: c.help for c in control.COMMANDS} == CONTROL


def test_a_command_that_runs_is_parsed_without_a_parser_for_every_other_command():
    """argparse builds a whole parser (and looks up its headings' translations) for each command listed; only
    --help and an unknown command need the list."""
    from executive.cli.main import COMMANDS, _parser

    def commands(parser):
        (sub,) = [a for a in parser._actions if a.dest == "command"]
        return set(sub.choices)
    assert commands(_parser("check")) == {"check"}
    assert commands(_parser("pause")) == {"pause"}
    assert commands(_parser(None)) == commands(_parser("--help")) == set(COMMANDS)


def test_an_unknown_command_is_still_told_every_command():
    proc = _run("-q", "nosuch")
    assert proc.returncode == 2
    assert "invalid choice: 'nosuch' (choose from 'run', 'check'," in proc.stderr and "'sim')" in proc.stderr


GC_PROBE = """
import gc, sys
from executive.cli import check
from executive.cli.main import main
run = check.run
check.run = lambda args: print("GC", gc.isenabled(), gc.get_freeze_count() > 0) or run(args)
if sys.argv[1] == "program":
    sys.argv[1:] = ["check", "missions/survey.yaml"]
    code = main()
else:
    code = main(["check", "missions/survey.yaml"])
print("AFTER", gc.isenabled(), gc.get_freeze_count() > 0)
raise SystemExit(code)
"""


@pytest.mark.parametrize(("how", "during", "after"), [("program", "GC True True", "AFTER True True"),
                                                      ("in-process", "GC True False", "AFTER True False")])
def test_the_program_loads_its_modules_with_the_collector_paused_then_collects_as_usual(how, during, after):
    """Run as the program, start-up's long-lived objects are frozen out of the collector's way before the command
    runs, which runs with the collector on; a caller's own process is left as it was."""
    proc = subprocess.run([sys.executable, "-c", GC_PROBE, how], capture_output=True, text=True, timeout=60,
                          cwd=ROOT)
    assert proc.returncode == 0, proc.stderr
    assert during in proc.stdout and after in proc.stdout, proc.stdout
