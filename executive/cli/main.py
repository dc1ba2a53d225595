"""``bt-exec``: the entry point. Each command is a module of this package with ``NAME``, ``add_parser(sub)`` and
``run(args)``; this one parses the command line and hands it to the command's ``run``."""

from __future__ import annotations

import argparse
import gc
import importlib
import os
import sys
import types
from types import ModuleType

from executive import __version__
from executive.tree.outcome import EXIT_ABORTED, EXIT_BAD_INPUT

# A shell's status for a command ended by SIGPIPE (128 + 13): what `bt-exec replay LOG | head -1` ends with.
EXIT_BROKEN_PIPE = 141

# Each command's module (NAME, add_parser, run) and the line `bt-exec --help` gives it, in the order it lists them.
# Only the module of the command that runs is imported: `bt-exec check` never loads the campaign's or the
# API's code (tests/executive/cli/test_cli.py holds each line to the module's own help).
COMMAND_MODULES: dict[str, tuple[str, str]] = {
    "run": ("executive.cli.run", "fly a mission"),
    "check": ("executive.cli.check", "validate mission or tree files"),
    "upload": ("executive.cli.upload", "upload a mission and read it back"),
    "download": ("executive.cli.download", "download the mission"),
    "show": ("executive.cli.show", "print the items or PoIs of a file, each with where it came from"),
    "plan": ("executive.cli.plan", "the exact items a mission would upload, without connecting"),
    "render": ("executive.cli.render", "draw a mission's (or a tree file's) tree with graphviz"),
    "leaves": ("executive.cli.leaves",
               "list every leaf (bt-exec's, installed plugins', and those FILE names) with its ports"),
    "ports": ("executive.cli.ports", "list the serial ports (to find the Pixhawk or the Pi's UART)"),
    "replay": ("executive.cli.replay", "the timeline of a flight from its --log file"),
    "report": ("executive.cli.report", "a self-contained HTML report of a flight from its --log (and --tlog)"),
    "view": ("executive.cli.view", "replay a flight's --log in the live view's page (a browser at the address it "
             "prints)"),
    "campaign": ("executive.cli.campaign", "fly a mission many times on the simulator against random faults, each "
                 "flight checked against the rules, and report"),
    "fleet": ("executive.cli.fleet", "fly a fleet file: its work split over its vehicles, one executive each, "
              "re-planned when one drops out"),
    "setup-signing": ("executive.cli.setup_signing",
                      "give the autopilot a MAVLink 2 signing key (SETUP_SIGNING), or remove it"),
    "api-cert": ("executive.cli.api_cert",
                 "make a self-signed certificate and key for the onboard API over TLS, and print its fingerprint"),
}
# Requests to a flying bt-exec (executive.cli.control, one module for them all, imported as the others are: only
# for one of them, or the list), with their help lines (the test of the lines above holds these to the module's).
CONTROL = {
    "poi": "add a PoI to a flying mission, or skip one (through its --api)",
    "pause": "hold where it is (ArduCopter BRAKE, PX4 HOLD) until resume (or --for S)",
    "resume": "back to the mission at the item it left (once no other hold is left: --all ends them all)",
    "abort": "end the mission: RTL, or LAND where it is",
    "input": "set an input the tree declares (a detector's target_seen)",
}
SIM = "sim"
RUN = "run"
COMMANDS = (*COMMAND_MODULES, *CONTROL, SIM)


def command_module(name: str) -> ModuleType:
    """The module of command ``name`` (imported now, if it was not already)."""
    return importlib.import_module(COMMAND_MODULES[name][0])


def _on_first_use(name: str) -> None:
    """Import ``name`` only when something reads from it.

    mavutil imports three modules the executive never uses: ``mavexpression`` (for recv_match conditions), which
    brings mavextra and numpy (about 15 MB and 0.1 s, more on a Pi), MAVLink 1's ``all`` dialect (for
    PyInstaller), and ``ssl`` (for wss: links; about 4 MB). Each is put in ``sys.modules`` as a stand-in that
    imports the real module the first time one of its attributes is read, so anything that does use them still
    works.
    """
    if name in sys.modules or "pymavlink.mavutil" in sys.modules:  # too late: mavutil has the real one
        return
    stand_in = types.ModuleType(name, f"{name}, imported on first use (executive/cli/main.py)")

    def __getattr__(attr: str) -> object:
        if sys.modules.get(name) is stand_in:
            del sys.modules[name]
        real = importlib.import_module(name)
        stand_in.__dict__.update(vars(real))
        return getattr(real, attr)

    stand_in.__getattr__ = __getattr__  # type: ignore[method-assign]
    sys.modules[name] = stand_in


def defer_unused_imports() -> None:
    """Before mavutil is first imported (executive.mavlink.mavutil_v2): three of its imports on first use."""
    for name in ("pymavlink.mavexpression", "pymavlink.dialects.v10.all", "ssl"):
        _on_first_use(name)


def _parser(chosen: str | None) -> argparse.ArgumentParser:
    """The command line, with the whole parser of command ``chosen``; and, unless ``chosen`` is a command, only the
    name and help of every command (for --help and the choices an unknown command is told: argparse builds a
    parser of its own for each, and looks up its headings' translations)."""
    listed = chosen not in COMMANDS
    p = argparse.ArgumentParser(prog="bt-exec", allow_abbrev=False,
                                description="Behaviour-tree mission executive for MAVLink "
                                "autopilots. `bt-exec MISSION.yaml` is `bt-exec run MISSION.yaml`.")
    p.add_argument("--version", action="version", version=f"bt-exec {__version__}")
    sub = p.add_subparsers(dest="command", metavar="COMMAND")
    for name, (_, line) in COMMAND_MODULES.items():
        if name == chosen:
            module = command_module(name)
            module.add_parser(sub).set_defaults(handler=module.run)
        elif listed:
            sub.add_parser(name, help=line, add_help=False)
    for name, line in CONTROL.items():
        if chosen == name:
            from executive.cli.control import COMMANDS as REQUESTS
            command = {c.NAME: c for c in REQUESTS}[name]
            command.add_parser(sub).set_defaults(handler=command.run)
        elif listed:
            sub.add_parser(name, help=line, add_help=False)
    if listed:  # the simulator is imported only for `bt-exec sim` (main() hands it its own parser)
        sub.add_parser(SIM, help="run the simulated autopilot (bt-exec sim --help)", add_help=False)
    return p


def _sim_parser() -> argparse.ArgumentParser:
    from executive.cli.options import verbosity
    from executive.sim.cli import parser, run
    s = parser()
    verbosity(s)
    s.set_defaults(command=SIM, handler=run)
    return s


def main(argv: list[str] | None = None) -> int:
    """The command's exit code; every command ends quietly on a closed pipe (``bt-exec replay LOG | head -1``).

    Run as the program (``argv`` None), the command's modules load with the cyclic collector paused: see
    :func:`_started`."""
    paused = argv is None and gc.isenabled()
    if paused:
        gc.disable()
    try:
        code = _main(argv, paused)
        sys.stdout.flush()  # a reader gone is found here, not in the interpreter's own flush at exit
        return code
    except BrokenPipeError:
        _quiet_stdout()
        return EXIT_BROKEN_PIPE


def _main(argv: list[str] | None, paused: bool = False) -> int:
    defer_unused_imports()
    argv = list(sys.argv[1:] if argv is None else argv)
    if argv and argv[0] not in COMMANDS and not argv[0].startswith("-"):
        argv.insert(0, RUN)
    is_sim = bool(argv) and argv[0] == SIM
    try:
        parser = _sim_parser() if is_sim else _parser(argv[0] if argv else None)
    finally:
        if paused:
            _started()
    try:
        args = parser.parse_args(argv[1:] if is_sim else argv)
    except SystemExit as exc:
        return EXIT_BAD_INPUT if exc.code else 0
    if args.command is None:
        parser.print_help()
        return EXIT_BAD_INPUT
    from executive.cli.options import setup_logging
    setup_logging(args.verbose, args.quiet)
    try:
        code: int = args.handler(args)
        return code
    except KeyboardInterrupt:  # before the runner's own SIGINT handling is in place
        print("bt-exec: interrupted", file=sys.stderr)
        return EXIT_ABORTED


def _started() -> None:
    """The command's modules are loaded. What they built (classes, tables, dataclasses' methods) lives as long as
    the process; the collector's passes over that growing heap, which is never garbage, were about a twentieth of
    ``bt-exec check``'s instructions. It is frozen out of the collector's way (``gc.freeze``, which the gc docs
    advise before a fork too) and collection runs as usual from here. Only where ``main`` paused the collector:
    a caller's own process (a test calling ``main([...])``) is left as it was."""
    gc.freeze()
    gc.enable()


def _quiet_stdout() -> None:
    """Nobody reads stdout any more (``| head``): what is left in its buffer goes to devnull, so that the
    interpreter's flush at exit does not say it failed (Python's signal module, "Note on SIGPIPE")."""
    try:
        devnull = os.open(os.devnull, os.O_WRONLY)
        os.dup2(devnull, sys.stdout.fileno())
    except (OSError, ValueError, AttributeError):  # a stdout with no file descriptor (a test's capture)
        pass


if __name__ == "__main__":
    sys.exit(main())
