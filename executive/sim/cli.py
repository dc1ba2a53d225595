"""``bt-exec sim``: run the simulated autopilot until stopped."""

from __future__ import annotations

import argparse
import hashlib
import os
import signal
import sys
import threading
from types import FrameType

from executive.schema.ports import Port, option
from executive.sim import px4
from executive.sim.autopilot import SimAutopilot
from executive.sim.faults import FAULT_HELP, FaultError, parse_fault
from executive.sim.parameters import DEFAULTS, parse_assignment
from executive.sim.transport import MemoryTransport, PtyTransport, UdpTransport
from executive.sim.vehicle_model import Config

SPEEDUP_PORT = Port("speedup", float, 1.0, "simulated seconds per wall second", minimum=0.01, maximum=1000)
SYSID_PORT = Port("sysid", int, 1, "the simulator's MAVLink system id", minimum=1, maximum=255)


def parse_home(text: str) -> tuple[float, float, float]:
    """``LAT,LON,ALT`` (degrees, degrees, metres MSL), each a finite number and a place on Earth."""
    try:
        lat, lon, alt = (float(v) for v in text.split(","))
    except ValueError:
        raise ValueError(f"{text!r}: expected LAT,LON,ALT (degrees, degrees, metres above sea level)") from None
    if not (-90 <= lat <= 90 and -180 <= lon <= 180 and -500 <= alt <= 10000):
        raise ValueError(f"{text!r}: expected a latitude from -90 to 90, a longitude from -180 to 180 and an "
                         f"altitude from -500 to 10000 m")
    return lat, lon, alt


def home_option(text: str) -> tuple[float, float, float]:
    """argparse's ``type`` for a home: the same checks, exit 2."""
    try:
        return parse_home(text)
    except ValueError as exc:
        raise argparse.ArgumentTypeError(str(exc)) from exc


def signing_key(path: str) -> bytes:
    """argparse's ``type`` for ``--signing-key``: 32 bytes as they are, or a passphrase's SHA-256."""
    try:
        with open(path, "rb") as f:
            data = f.read()
    except OSError as exc:
        raise argparse.ArgumentTypeError(f"{path}: cannot read the signing key: {exc.strerror or exc}") from exc
    if len(data) == 32:
        return data
    lines = [line.strip() for line in data.decode("utf-8", "replace").splitlines() if line.strip()]
    if len(lines) != 1:
        raise argparse.ArgumentTypeError(f"{path}:1: expected a 32-byte key or a passphrase on one line of text")
    return hashlib.sha256(lines[0].encode("utf-8")).digest()


def add_arguments(p: argparse.ArgumentParser) -> None:
    where = p.add_mutually_exclusive_group()
    where.add_argument("--listen", default="udpin:127.0.0.1:14550", metavar="udpin:HOST:PORT",
                       help="UDP address to listen on (port 0: any free port, printed) [%(default)s]")
    where.add_argument("--pty", action="store_true", help="serve on a pseudo-terminal (its path is printed)")
    p.add_argument("--pty-baud", type=int, default=None, metavar="BAUD",
                   help="with --pty: carry bytes no faster than a serial line at BAUD would, each way "
                        "(e.g. 57600, a telemetry radio) [as fast as written]")
    p.add_argument("--autopilot", choices=("ardupilot", "px4"), default="ardupilot",
                   help="whose personality: ArduCopter or PX4 (executive/sim/px4.py) [%(default)s]")
    p.add_argument("--speedup", type=option(SPEEDUP_PORT), default=SPEEDUP_PORT.default,
                   help="simulated seconds per wall second [%(default)s]")
    p.add_argument("--sysid", type=option(SYSID_PORT), default=SYSID_PORT.default, metavar="N",
                   help="its MAVLink system id, 1 to 255 (a fleet's vehicle k is k) [%(default)s]")
    p.add_argument("--home", type=home_option, default=None, metavar="LAT,LON,ALT",
                   help="home (ALT metres MSL) [-30.0720,-51.1200,70]")
    p.add_argument("--fault", action="append", default=[], metavar="KIND:VALUE[@T]", help="inject a fault (below)")
    p.add_argument("--param", action="append", default=[], metavar="NAME=VALUE",
                   help="a parameter at start, e.g. BATT_FS_LOW_ACT=2 (ArduCopter's: executive/sim/parameters.py; "
                        "PX4's: SIM_BAT_MIN_PCT, SIM_BAT_DRAIN, MIS_TAKEOFF_ALT)")
    p.add_argument("--trace", default=None, metavar="FILE.jsonl", help="log every message and vehicle event")
    p.add_argument("--gps-delay", type=float, default=None, metavar="S",
                   help="sim seconds to 3D fix [ArduCopter 40, PX4 2]")
    p.add_argument("--prearm", type=float, default=None, metavar="S",
                   help="sim seconds of 'PreArm: Need Alt Estimate' [ArduCopter 8; PX4 refuses arming for 4]")
    p.add_argument("--capacity", type=int, help="mission items stored, home included [650 as ArduCopter 4.1 SITL, "
                                                "10000 as PX4 1.17 SITL]")
    p.add_argument("--cruise", type=float, default=None, metavar="M/S", help="cruise speed [ArduCopter 10, PX4 5]")
    p.add_argument("--signing-key", type=signing_key, default=None, metavar="FILE",
                   help="MAVLink 2 signing: a 32-byte key file or a one-line passphrase (SHA-256, as MAVProxy); "
                        "sign everything, take only what verifies")
    p.add_argument("--seed", type=int, default=None, help="random seed for loss faults")
    p.add_argument("--full-telemetry", action="store_true",
                   help="stream every message ArduCopter would, ~450 messages/s in all (a load test)")
    p.add_argument("--duration", type=float, default=None, metavar="S", help="stop after S wall seconds")
    p.add_argument("--exit-with-stdin", action="store_true",
                   help="stop when stdin closes (the parent that started it, --sim, has ended, even killed)")


# Simulated seconds: ArduCopter SITL takes ~40 s to a position; PX4 SITL is ready within ~4 s.
ARDUPILOT_TIMING = {"gps_delay_s": 40.0, "prearm_s": 8.0, "boot_s": 3.0}
PX4_TIMING = {"gps_delay_s": 2.0, "prearm_s": 4.0, "boot_s": 1.0}
PX4_CRUISE_MPS = 5.0  # MPC_XY_CRUISE's default


def build(args: argparse.Namespace, memory: bool = False) -> SimAutopilot:
    """Raises ValueError (FaultError) on a bad argument. With ``memory``, its bytes go through a MemoryTransport
    (the stepped clock's, in this process) instead of ``--listen``."""
    px4_like = args.autopilot == "px4"
    defaults = PX4_TIMING if px4_like else ARDUPILOT_TIMING
    cfg = Config(gps_delay_s=defaults["gps_delay_s"] if args.gps_delay is None else args.gps_delay,
                 prearm_s=defaults["prearm_s"] if args.prearm is None else args.prearm,
                 boot_s=defaults["boot_s"],
                 cruise_mps=args.cruise if args.cruise is not None else PX4_CRUISE_MPS if px4_like else 10.0)
    if args.home:
        cfg.home_lat, cfg.home_lon, cfg.home_alt_msl = args.home if isinstance(args.home, tuple) \
            else parse_home(args.home)
    faults = [parse_fault(f) for f in args.fault]
    params = dict(parse_assignment(a, px4.PARAMS if px4_like else DEFAULTS) for a in args.param)
    transport: PtyTransport | UdpTransport | MemoryTransport
    if args.pty_baud is not None and (not args.pty or args.pty_baud <= 0):
        raise ValueError(f"--pty-baud {args.pty_baud}: expected a rate above 0, with --pty")
    sysid = args.sysid
    if memory:
        transport = MemoryTransport(system=sysid, seed=args.seed)
    elif args.pty:
        transport = PtyTransport(baud=args.pty_baud, system=sysid, seed=args.seed)
    else:
        url = args.listen
        if not url.startswith("udpin:") or url.count(":") != 2:
            raise ValueError(f"--listen {url!r}: expected udpin:HOST:PORT")
        _, host, port = url.split(":")
        if not port.isdigit() or not 0 <= int(port) <= 65535:
            raise ValueError(f"--listen {url!r}: expected a port from 0 to 65535")
        transport = UdpTransport(host, int(port), system=sysid, seed=args.seed)
    if args.signing_key is not None:
        transport.sign_with(args.signing_key)
    return SimAutopilot(transport, cfg, args.speedup, faults, args.capacity, args.trace, params, args.autopilot,
                        args.full_telemetry)


def parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(prog="bt-exec sim", allow_abbrev=False,
                                description="Simulated ArduCopter-like autopilot "
                                "(sysid 1 or --sysid, compid 1) speaking MAVLink 2.",
                                epilog=FAULT_HELP, formatter_class=argparse.RawDescriptionHelpFormatter)
    add_arguments(p)
    return p


def main(argv: list[str] | None = None) -> int:
    return run(parser().parse_args(argv))


def run(args: argparse.Namespace) -> int:
    try:
        sim = build(args)
    except (FaultError, ValueError, OSError) as exc:
        print(f"bt-exec sim: {exc}", file=sys.stderr)
        return 2
    where = sim.transport.url
    if args.pty:
        print(f"pty {where}: connect with --connect {where} --baud {args.pty_baud or 921600}", flush=True)
    else:  # the executive's side of a UDP link it does not listen on is udpout: (udpin: would be taken)
        print(f"listening on {where}: connect with --connect {where.replace('udpin:', 'udpout:', 1)}", flush=True)

    def stop(signum: int, frame: FrameType | None) -> None:
        sim._stop.set()

    signal.signal(signal.SIGTERM, stop)
    signal.signal(signal.SIGINT, stop)
    if args.exit_with_stdin:
        def watch_parent() -> None:
            # os.read on the descriptor, not sys.stdin: a daemon thread blocked inside the buffered reader holds
            # its lock, and the interpreter then aborts at exit ("could not acquire lock ... at shutdown").
            while os.read(sys.stdin.fileno(), 4096):
                pass  # end of file: the parent's end of the pipe is closed
            sim.stop()
        threading.Thread(target=watch_parent, name="sim-parent-watch", daemon=True).start()
    sim.run(args.duration)
    return 0
