"""The simulated ArduCopter's parameters: the few it acts on, with ArduCopter's defaults.

Set and read over MAVLink (PARAM_SET, PARAM_REQUEST_READ, PARAM_REQUEST_LIST,
answered with PARAM_VALUE) or with ``--param NAME=VALUE`` at start, the way
SITL takes ``--defaults``. A name the simulator does not have is not
answered, as ArduPilot does not answer a PARAM_SET for a parameter it lacks.
Defaults as read from ArduCopter 4.1 SITL (copter.parm loaded), except
BATT_CAPACITY, which is the simulated pack's own.
"""

from __future__ import annotations

DEFAULTS: dict[str, float] = {
    # AP_BattMonitor: thresholds (0: off) and the failsafe actions
    # (0 none, 1 land, 2 RTL, 3 SmartRTL or RTL, 4 SmartRTL or land, 5 terminate).
    "BATT_CAPACITY": 5100.0,   # mAh; the remaining % is read against it
    "BATT_LOW_VOLT": 10.5,
    "BATT_LOW_MAH": 0.0,
    "BATT_CRT_VOLT": 0.0,
    "BATT_CRT_MAH": 0.0,
    "BATT_LOW_TIMER": 10.0,    # s a voltage must stay below its threshold
    "BATT_FS_LOW_ACT": 0.0,
    "BATT_FS_CRT_ACT": 0.0,
    # AC_Fence (FENCE_TYPE bits: 1 maximum altitude, 2 circle around home, 4 the uploaded polygons and circles;
    # FENCE_ACTION 0 report, 1 RTL or land, 2 land, 3 SmartRTL or RTL, 4 brake or land) and AP_Rally.
    "FENCE_ENABLE": 0.0,
    "FENCE_TYPE": 7.0,
    "FENCE_ACTION": 1.0,
    "FENCE_ALT_MAX": 100.0,
    "FENCE_RADIUS": 150.0,
    "FENCE_MARGIN": 2.0,
    "RALLY_INCL_HOME": 1.0,
    # ModeRTL: the altitude above home (cm) an RTL climbs to first; 0: it returns at its own altitude.
    "RTL_ALT": 1500.0,
    # SITL's steady wind: its speed (m/s) and the direction it comes from (degrees), as ArduPilot's SIM_WIND_*.
    "SIM_WIND_SPD": 0.0,
    "SIM_WIND_DIR": 180.0,
}
# MAV_PARAM_TYPE of each parameter that is not a float (REAL32), as ArduCopter 4.1 SITL reports them.
TYPES: dict[str, int] = {"BATT_FS_LOW_ACT": 2, "BATT_FS_CRT_ACT": 2, "FENCE_ENABLE": 2, "FENCE_TYPE": 2,
                         "FENCE_ACTION": 2, "RALLY_INCL_HOME": 2, "RTL_ALT": 4}


def parse_assignment(text: str, known_params: dict[str, float] = DEFAULTS) -> tuple[str, float]:
    """``NAME=VALUE`` for ``--param``; ValueError naming the expected form."""
    name, sep, value = text.partition("=")
    name = name.strip().upper()
    if not sep or name not in known_params:
        known = ", ".join(known_params)
        raise ValueError(f"--param {text!r}: expected NAME=VALUE with NAME one of {known}")
    try:
        return name, float(value)
    except ValueError:
        raise ValueError(f"--param {text!r}: {value!r} is not a number") from None
