"""Nothing but the running tree changes the flight (issue 13): every arm, mode change, mission start,
return, landing or upload the executive sends starts in a leaf of the tree, through the vehicle interface.

Two views. In the source: only the vehicle interface's protocol modules build such messages, the link itself
sends only its heartbeat and stream requests, and the leaves never touch the link. In a flight: the survey
flown against the simulator with a battery emergency, every such message sent is traced to its origin, a
leaf's ``initialise``/``update``/``terminate`` calling the vehicle interface, or a protocol exchange (a resend,
an item asked for) that such a call started.
"""

import ast
import json
import subprocess
import sys

import pytest

from tests.conftest import ROOT

# Messages that change what the vehicle does, and the MAV_CMDs that do.
FLIGHT_MESSAGES = {"set_mode", "mission_count", "mission_item_int", "mission_item", "mission_clear_all",
                   "mission_set_current", "mission_write_partial_list", "set_position_target_global_int",
                   "set_position_target_local_ned", "manual_control", "rc_channels_override"}
BUILDERS = {  # module -> the messages it may build
    "executive/mavlink/commands.py": {"command_long"},
    "executive/mavlink/mission_transfer.py": {"mission_ack"},
    "executive/mavlink/mission_upload.py": {"mission_count"},
    "executive/mavlink/mission_download.py": {"mission_request_list", "mission_request_int"},
    "executive/mavlink/mission_items.py": {"mission_item_int", "mission_item"},
    "executive/mavlink/mission_current.py": {"mission_set_current"},
    "executive/mavlink/link.py": {"heartbeat"},
    "executive/mavlink/streams.py": {"command_long", "request_data_stream"},
}


def _encoders(path):
    """(message, line, the call's node) for each ``*.<message>_encode(...)`` / ``*_send(...)`` in a module."""
    tree = ast.parse(path.read_text())
    for node in ast.walk(tree):
        if isinstance(node, ast.Call) and isinstance(node.func, ast.Attribute):
            name = node.func.attr
            for suffix in ("_encode", "_send"):
                if name.endswith(suffix) and name != "_send":
                    yield name[: -len(suffix)], node.lineno, node


def test_only_the_vehicle_interfaces_modules_build_flight_messages():
    offenders = []
    for path in sorted([*(ROOT / "executive").rglob("*.py"), *(ROOT / "behaviours").glob("*.py")]):
        rel = str(path.relative_to(ROOT))
        if rel.startswith(("executive/sim/", "executive/sitl/")):
            continue  # the simulator plays the autopilot; a SITL campaign's ground station, the pilot and faults
        for message, line, node in _encoders(path):
            if message in FLIGHT_MESSAGES | {"command_long", "command_int"} and message not in BUILDERS.get(rel, ()):
                offenders.append(f"{rel}:{line}: {message}")
            if rel == "executive/mavlink/streams.py" and message == "command_long":
                command = ast.unparse(node.args[2])  # the link asks for streams, nothing else
                if command not in ("mavlink.MAV_CMD_SET_MESSAGE_INTERVAL", "mavlink.MAV_CMD_REQUEST_MESSAGE"):
                    offenders.append(f"{rel}:{line}: command_long {command}")
    assert offenders == []


def test_leaves_never_touch_the_link():
    """They read pymavlink's constants (MAV_CMD_*, MAV_MODE_*), nothing more."""
    for path in sorted((ROOT / "behaviours").glob("*.py")):
        text = path.read_text()
        for forbidden in ("executive.mavlink.link", "MavlinkLink", "mavutil", "._link", ".mav.", "_encode("):
            assert forbidden not in text, f"{path.name} mentions {forbidden}"


PROBE = r"""
import json, sys, traceback
from executive.mavlink import commands, link, mission_transfer

ROOT = sys.argv[1]
FLIGHT_COMMANDS = {400, 176, 300, 20, 21, 22, 224, 192}  # ARM_DISARM, DO_SET_MODE, MISSION_START, RTL, LAND,
#                                                           TAKEOFF, DO_SET_MISSION_CURRENT, DO_REPOSITION
FLIGHT_TYPES = {"SET_MODE", "MISSION_COUNT", "MISSION_ITEM_INT", "MISSION_ITEM", "MISSION_CLEAR_ALL",
                "MISSION_SET_CURRENT"}
LEAF_METHODS = {"setup", "initialise", "update", "terminate"}
from_tree, sent, bad = set(), [], []


def by_the_tree(frames):
    # A leaf's method, calling the vehicle interface.
    leaf = any("/behaviours/" in f.filename and f.name in LEAF_METHODS for f in frames)
    vehicle = any(f.filename.endswith("executive/vehicle/mavlink_vehicle.py") for f in frames)
    return leaf and vehicle


def started(original):
    def init(self, *a, **kw):
        original(self, *a, **kw)
        if by_the_tree(traceback.extract_stack()):
            from_tree.add(id(self))
    return init


commands.CommandRequest.__init__ = started(commands.CommandRequest.__init__)
mission_transfer.MissionTransfer.__init__ = started(mission_transfer.MissionTransfer.__init__)
original_send = link.MavlinkLink.send


def send(self, msg):
    kind = msg.get_type()
    flight = kind in FLIGHT_TYPES or (kind in ("COMMAND_LONG", "COMMAND_INT") and msg.command in FLIGHT_COMMANDS)
    if flight:
        stack = traceback.extract_stack()
        frame, handler = sys._getframe(1), None
        while frame is not None:  # the protocol exchange this send belongs to, if any
            owner = frame.f_locals.get("self")
            if isinstance(owner, (commands.CommandRequest, mission_transfer.MissionTransfer)):
                handler = owner
                break
            frame = frame.f_back
        ok = by_the_tree(stack) or (handler is not None and id(handler) in from_tree)
        what = kind + (f" {msg.command}" if kind.startswith("COMMAND") else "")
        sent.append(what)
        if not ok:
            bad.append(what + " from " + " < ".join(f"{f.filename.rsplit('/', 1)[-1]}:{f.name}" for f in stack[-6:]))
    return original_send(self, msg)


link.MavlinkLink.send = send
from executive.cli.main import main
code = main(["run", ROOT + "/missions/survey.yaml", "--sim", "--speedup", "50", "--sim-fault", "battery:20@armed+30",
             "-q"])
print(json.dumps({"code": code, "sent": sent, "bad": bad}))
"""


@pytest.mark.slow
@pytest.mark.timeout(120)
def test_in_flight_every_flight_command_starts_in_a_leaf():
    proc = subprocess.run([sys.executable, "-c", PROBE, str(ROOT)], capture_output=True, text=True, cwd=ROOT,
                          timeout=110)
    assert proc.returncode == 0, proc.stderr[-2000:]
    out = json.loads(proc.stdout.strip().splitlines()[-1])
    assert out["code"] == 1  # the battery-low emergency ended it: RTL
    kinds = set(out["sent"])
    assert {"MISSION_COUNT", "MISSION_ITEM_INT", "COMMAND_LONG 400", "COMMAND_LONG 176", "COMMAND_LONG 300"} <= kinds
    assert out["bad"] == []
