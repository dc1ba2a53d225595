"""What the simulated autopilot says on the wire, by whose firmware it plays: ArduCopter's or PX4's.

The flight itself is the vehicle model's (executive/sim/vehicle_model.py); a
personality is the autopilot's voice: its HEARTBEAT and MISSION_CURRENT, how
it answers a mode change, which STATUSTEXTs a vehicle event makes, and what
it streams without being asked. One instance per simulated autopilot.
"""

from __future__ import annotations

from typing import Any, Protocol

from pymavlink.dialects.v20 import ardupilotmega as mavlink2

from executive.sim import parameters, px4
from executive.sim.mission_server import MissionServer
from executive.sim.vehicle_model import MODE_NAMES, MODES, VehicleModel

M = mavlink2
Result = tuple[int, "str | None"]


class SimAutopilot(Protocol):
    """What a personality uses of the simulated autopilot (executive/sim/autopilot.py)."""

    model: VehicleModel
    mav: Any
    server: MissionServer
    intervals: dict[int, float]
    personality: ArduCopter

    def send(self, msg: Any) -> bool: ...

    def text(self, text: str, severity: int = M.MAV_SEVERITY_INFO) -> None: ...

    def boot_ms(self) -> int: ...


class ArduCopter:
    """ArduCopter 4.x, as ../shared/ardupilot-sitl/README.md measures it."""

    name = "ardupilot"
    flight_sw_version = 0x04050000
    signing = True  # SETUP_SIGNING is ArduPilot's (GCS_Signing); PX4 ignores it
    mission_capacity = 650  # items, home included: ArduCopter 4.1 SITL answers a MISSION_COUNT of 651 NO_SPACE
    param_types = parameters.TYPES  # integer parameters' MAV_PARAM_TYPE; the rest are REAL32
    param_bytewise = False  # ArduPilot casts an integer parameter to the float PARAM_VALUE carries

    def configure(self, sim: SimAutopilot) -> None:
        """Set the mission server and the unasked streams up (ArduPilot streams only what a GCS asks for)."""

    def heartbeat(self, m: VehicleModel, mav: Any) -> Any:
        base = M.MAV_MODE_FLAG_CUSTOM_MODE_ENABLED | M.MAV_MODE_FLAG_STABILIZE_ENABLED
        if m.armed:
            base |= M.MAV_MODE_FLAG_SAFETY_ARMED
        if m.mode in ("AUTO", "GUIDED", "RTL", "LAND"):
            base |= M.MAV_MODE_FLAG_GUIDED_ENABLED | M.MAV_MODE_FLAG_AUTO_ENABLED
        return mav.heartbeat_encode(M.MAV_TYPE_QUADROTOR, M.MAV_AUTOPILOT_ARDUPILOTMEGA, base,
                                    MODES[m.mode], m.system_status)

    def mission_current(self, m: VehicleModel, mav: Any) -> Any:
        return mav.mission_current_encode(m.mission_seq, len(m.mission))

    def position_before_fix(self, sim: SimAutopilot, m: VehicleModel, mav: Any) -> Any:
        # No EKF origin yet: ArduCopter 4.1 SITL already streams it, with lat/lon 0 (seen in CI).
        return mav.global_position_int_encode(sim.boot_ms(), 0, 0, 0, int(m.alt * 1000), 0, 0, 0, 0)

    def stream_scale(self, speedup: float) -> float:
        """Stream periods in wall seconds per nominal second: ArduPilot SITL's rates are wall-clock."""
        return 1.0

    def pilot_mode(self, name: str) -> str:
        """The mode flown when the RC pilot's switch (the mode:NAME@T fault) selects ``name``."""
        return name

    def drain_battery_to(self, m: VehicleModel, pct: float) -> None:
        m.used_ah = max(m.used_ah, m.used_ah_at_boot + m.cfg.capacity_ah * (1 - pct / 100.0))

    def text_chunks(self, text: str) -> list[str]:
        """A STATUSTEXT as sent: ArduPilot truncates to the field's 50 characters."""
        return [text[:50]]

    def command(self, m: VehicleModel, cmd: int, p: list[float]) -> Result | None:
        """The answer to a COMMAND_LONG/INT this autopilot answers its own way, or None."""
        if cmd == M.MAV_CMD_DO_SET_MODE:
            if not int(p[0]) & M.MAV_MODE_FLAG_CUSTOM_MODE_ENABLED:
                return M.MAV_RESULT_UNSUPPORTED, None
            name = MODE_NAMES.get(int(p[1]))
            return m.set_mode(name) if name else (M.MAV_RESULT_UNSUPPORTED, None)
        return None

    def acks_at_once(self, cmd: int) -> bool:
        """Whether ``cmd`` gets an ACCEPTED before its real result (PX4's DO_SET_MODE)."""
        return False

    def set_mode(self, m: VehicleModel, custom_mode: int) -> Result:
        """The SET_MODE message (ArduPilot acks it as command 11)."""
        name = MODE_NAMES.get(custom_mode)
        return m.set_mode(name) if name else (M.MAV_RESULT_UNSUPPORTED, None)

    def on_event(self, sim: SimAutopilot, name: str, fields: dict[str, Any]) -> None:
        """What a vehicle event puts on the wire: ArduCopter's texts, as SITL sends them."""
        if name == "item_reached":
            sim.send(sim.mav.mission_item_reached_encode(fields["seq"]))
            sim.text(f"Reached command #{fields['seq']}")
        elif name == "mission_item":
            cmd = M.enums["MAV_CMD"].get(fields["command"])
            label = cmd.name.replace("MAV_CMD_NAV_", "").replace("MAV_CMD_", "") if cmd else str(fields["command"])
            sim.text(f"Mission: {fields['seq']} {label.title()}")
        elif name == "battery_failsafe":
            sim.text(f"Battery 1 is {fields['level']} {fields['voltage']:.2f}V used {fields['used_mah']:.0f} mAh",
                     M.MAV_SEVERITY_WARNING)
            if fields["action"]:
                sim.text("Battery Failsafe", M.MAV_SEVERITY_WARNING)
        elif name == "failsafe":
            sim.text("EKF variance", M.MAV_SEVERITY_CRITICAL)
            sim.text("EKF Failsafe: changed to LAND Mode", M.MAV_SEVERITY_CRITICAL)
        elif name == "disarmed":
            sim.text("Disarming motors")
        elif name == "armed":
            sim.text("Arming motors")

    def tick(self, sim: SimAutopilot) -> None:
        """What this autopilot repeats by itself, once a loop."""


class Px4(ArduCopter):
    """PX4 1.17 SITL with SIH, where it differs from ArduCopter (executive/sim/px4.py has the facts)."""

    name = "px4"
    flight_sw_version = px4.FLIGHT_SW_VERSION
    signing = False
    mission_capacity = 10000  # PX4 1.17 SITL answers a MISSION_COUNT of 10001 NO_SPACE
    param_types = px4.PARAM_TYPES
    param_bytewise = True  # MAV_PROTOCOL_CAPABILITY_PARAM_ENCODE_BYTEWISE

    def __init__(self) -> None:
        self._reached_repeats: list[list[float]] = []  # [seq, next sim time, sends left]

    def configure(self, sim: SimAutopilot) -> None:
        sim.server.legacy_requests = False  # PX4 asks with MISSION_REQUEST_INT
        sim.server.home_slot = False
        sim.server.store = px4.store
        sim.server.store_fence_or_rally = px4.store_fence_or_rally
        sim.server.fence_problem = px4.fence_problem
        sim.server.read_frame = px4.read_frame
        sim.server.rally_places = lambda items: px4.rtl_places(items)[0]
        for msg_id, hz in px4.STREAMS_HZ.items():  # unasked, in simulated time (stream_scale)
            sim.intervals[msg_id] = 1.0 / hz

    def heartbeat(self, m: VehicleModel, mav: Any) -> Any:
        return mav.heartbeat_encode(M.MAV_TYPE_QUADROTOR, M.MAV_AUTOPILOT_PX4,
                                    px4.BASE_MODE_ARMED if m.armed else px4.BASE_MODE_DISARMED,
                                    px4.custom_mode(px4.PX4_NAME[m.mode]), m.system_status)

    def mission_current(self, m: VehicleModel, mav: Any) -> Any:
        state = (px4.MISSION_STATE_NO_MISSION if not m.mission else px4.MISSION_STATE_COMPLETE
                 if m.mission_complete else px4.MISSION_STATE_ACTIVE if m.mission_running
                 else px4.MISSION_STATE_NOT_STARTED)
        return mav.mission_current_encode(m.mission_seq, len(m.mission) or 65535, state,
                                          1 if m.mode == "AUTO" else 2)

    def position_before_fix(self, sim: SimAutopilot, m: VehicleModel, mav: Any) -> Any:
        return None

    def stream_scale(self, speedup: float) -> float:
        # PX4's lockstep SITL keeps its rates in simulated time.
        return 1.0 / speedup if speedup > 0 else 1.0

    def pilot_mode(self, name: str) -> str:
        return px4.FLOWN_AS.get(name, name)  # PX4's names (POSCTL, LOITER...), flown as the model's own

    def drain_battery_to(self, m: VehicleModel, pct: float) -> None:
        m.px4_pct = min(m.px4_pct, pct)
        m.params["SIM_BAT_MIN_PCT"] = min(m.params["SIM_BAT_MIN_PCT"], pct)

    def text_chunks(self, text: str) -> list[str]:
        return px4.chunks(text) if len(text) > 50 else [text]

    def command(self, m: VehicleModel, cmd: int, p: list[float]) -> Result | None:
        if cmd != M.MAV_CMD_DO_SET_MODE:
            return None
        name = px4.mode_from_params(p[1], p[2])
        if name is None:
            return M.MAV_RESULT_TEMPORARILY_REJECTED, "Unsupported auto mode"
        if name in px4.NOT_AVAILABLE:
            text = f"Switching to {px4.NOT_AVAILABLE[name]} is currently not available"
            return M.MAV_RESULT_TEMPORARILY_REJECTED, text
        return m.set_mode(px4.FLOWN_AS[name])

    def acks_at_once(self, cmd: int) -> bool:
        return bool(cmd == M.MAV_CMD_DO_SET_MODE)

    def set_mode(self, m: VehicleModel, custom_mode: int) -> Result:
        flown = px4.FLOWN_AS.get(px4.mode_from_params((custom_mode >> 16) & 0xFF, (custom_mode >> 24) & 0xFF) or "")
        return m.set_mode(flown) if flown else (M.MAV_RESULT_TEMPORARILY_REJECTED, None)

    def on_event(self, sim: SimAutopilot, name: str, fields: dict[str, Any]) -> None:
        m = sim.model
        if name == "item_reached":
            sim.send(sim.mav.mission_item_reached_encode(fields["seq"]))
            self._reached_repeats.append([fields["seq"], m.t + px4.REACHED_PERIOD_S, px4.REACHED_REPEATS - 1])
        elif name == "mission_complete":
            sim.text("Mission finished, loitering" if m.mode != "RTL" else "Mission finished")
        elif name == "mode" and fields["mode"] == "RTL":
            sim.text("Returning to launch")
            # PX4 1.17 SITL then flew off towards an undefined destination; the simulator flies to the others.
            if px4.rtl_places(sim.server.stores.get(M.MAV_MISSION_TYPE_RALLY, []))[1]:
                sim.text(px4.UNSUPPORTED_FRAME_TEXT, M.MAV_SEVERITY_CRITICAL)
        elif name == "disarmed":
            sim.text("Disarmed by landing" if fields["reason"] == "landed" else "Disarmed by external command")
        elif name == "landed":
            sim.text("Landing detected")
        # "Armed by external command" goes with the ack; PX4 has no battery or EKF failsafe texts at its defaults.

    def tick(self, sim: SimAutopilot) -> None:
        for repeat in self._reached_repeats:  # PX4 sends each ITEM_REACHED about 10 times, 1 s apart
            if sim.model.t >= repeat[1]:
                sim.send(sim.mav.mission_item_reached_encode(int(repeat[0])))
                repeat[1] += px4.REACHED_PERIOD_S
                repeat[2] -= 1
        self._reached_repeats = [r for r in self._reached_repeats if r[2] > 0]


PERSONALITIES: dict[str, type[ArduCopter]] = {"ardupilot": ArduCopter, "px4": Px4}
