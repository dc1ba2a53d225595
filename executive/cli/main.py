"""``bt-exec``: the entry point. Each command is a module of this package with ``NAME``, ``add_parser(sub)`` and
``run(args)``; this one parses the command line and hands it to the command's ``run``."""

from __future__ import annotations

import argparse
import importlib
import os
import sys
import types
from types import ModuleType

from executive import __version__
from executive.cli import (
    campaign,
    check,
    control,
    download,
    leaves,
    plan,
    ports,
    render,
    replay,
    report,
    run,
    setup_signing,
    show,
    upload,
    view,
)
from executive.cli.options import setup_logging
from executive.tree.outcome import EXIT_ABORTED, EXIT_BAD_INPUT

# A shell's status for a command ended by SIGPIPE (128 + 13): what `bt-exec replay LOG | head -1` ends with.
EXIT_BROKEN_PIPE = 141

# The order `bt-exec --help` lists them in; "sim" is the simulator's own command line (executive.sim.cli).
COMMAND_MODULES: tuple[ModuleType | control.Command, ...] = (
    run, check, upload, download, show, plan, render, leaves, ports, replay, report, view, campaign, setup_signing,
    *control.COMMANDS)
SIM = "sim"
COMMANDS = tuple(m.NAME for m in COMMAND_MODULES) + (SIM,)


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


def _parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(prog="bt-exec", allow_abbrev=False,
                                description="Behaviour-tree mission executive for MAVLink "
                                "autopilots. `bt-exec MISSION.yaml` is `bt-exec run MISSION.yaml`.")
    p.add_argument("--version", action="version", version=f"bt-exec {__version__}")
    sub = p.add_subparsers(dest="command", metavar="COMMAND")
    for command in COMMAND_MODULES:
        command.add_parser(sub).set_defaults(handler=command.run)
    # The simulator is imported only for `bt-exec sim` (main() hands it its own parser).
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
    """The command's exit code; every command ends quietly on a closed pipe (``bt-exec replay LOG | head -1``)."""
    try:
        code = _main(argv)
        sys.stdout.flush()  # a reader gone is found here, not in the interpreter's own flush at exit
        return code
    except BrokenPipeError:
        _quiet_stdout()
        return EXIT_BROKEN_PIPE


def _main(argv: list[str] | None) -> int:
    defer_unused_imports()
    argv = list(sys.argv[1:] if argv is None else argv)
    if argv and argv[0] not in COMMANDS and not argv[0].startswith("-"):
        argv.insert(0, run.NAME)
    is_sim = bool(argv) and argv[0] == SIM
    parser = _sim_parser() if is_sim else _parser()
    try:
        args = parser.parse_args(argv[1:] if is_sim else argv)
    except SystemExit as exc:
        return EXIT_BAD_INPUT if exc.code else 0
    if args.command is None:
        parser.print_help()
        return EXIT_BAD_INPUT
    setup_logging(args.verbose, args.quiet)
    try:
        code: int = args.handler(args)
        return code
    except KeyboardInterrupt:  # before the runner's own SIGINT handling is in place
        print("bt-exec: interrupted", file=sys.stderr)
        return EXIT_ABORTED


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
