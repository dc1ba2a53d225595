"""The simulated autopilot's telemetry: one encoder per message id, the stream groups and their rates.

An encoder takes the autopilot (for its boot clock and its personality), the
vehicle model and the pymavlink encoder, and returns the message, or None when
the autopilot would not send it now. What differs between ArduCopter and PX4
is the personality's (executive/sim/personality.py, executive/sim/px4.py).
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

from pymavlink.dialects.v20 import ardupilotmega as mavlink2

from executive.schema.clock import wall
from executive.sim.personality import SimAutopilot
from executive.sim.vehicle_model import VehicleModel

M = mavlink2
Encoder = Callable[[SimAutopilot, VehicleModel, Any], Any]

# REQUEST_DATA_STREAM groups, as ArduPilot fills them (the part we simulate).
STREAM_GROUPS = {
    M.MAV_DATA_STREAM_EXTENDED_STATUS: (M.MAVLINK_MSG_ID_SYS_STATUS, M.MAVLINK_MSG_ID_GPS_RAW_INT,
                                        M.MAVLINK_MSG_ID_MISSION_CURRENT),
    M.MAV_DATA_STREAM_POSITION: (M.MAVLINK_MSG_ID_GLOBAL_POSITION_INT,),
    M.MAV_DATA_STREAM_EXTRA1: (M.MAVLINK_MSG_ID_ATTITUDE,),
    M.MAV_DATA_STREAM_EXTRA2: (M.MAVLINK_MSG_ID_VFR_HUD,),
    M.MAV_DATA_STREAM_EXTRA3: (M.MAVLINK_MSG_ID_BATTERY_STATUS, M.MAVLINK_MSG_ID_EKF_STATUS_REPORT),
}
STREAM_GROUPS[M.MAV_DATA_STREAM_ALL] = tuple(m for g in STREAM_GROUPS.values() for m in g)
# Default rates (Hz) for SET_MESSAGE_INTERVAL with interval 0.
DEFAULT_HZ = {M.MAVLINK_MSG_ID_GLOBAL_POSITION_INT: 10.0, M.MAVLINK_MSG_ID_SYS_STATUS: 2.0}

# ``--full-telemetry``: every stream ArduCopter sends a GCS that asks for all of them, at least at these rates
# (Hz), about 450 messages/s in all, as ArduCopter SITL sends (../shared/ardupilot-sitl/README.md).
FULL_TELEMETRY_HZ = {
    M.MAVLINK_MSG_ID_ATTITUDE: 50, M.MAVLINK_MSG_ID_GLOBAL_POSITION_INT: 50, M.MAVLINK_MSG_ID_LOCAL_POSITION_NED: 50,
    M.MAVLINK_MSG_ID_VFR_HUD: 50, M.MAVLINK_MSG_ID_RAW_IMU: 50,
    M.MAVLINK_MSG_ID_SCALED_PRESSURE: 25, M.MAVLINK_MSG_ID_SERVO_OUTPUT_RAW: 25, M.MAVLINK_MSG_ID_RC_CHANNELS: 25,
    M.MAVLINK_MSG_ID_NAV_CONTROLLER_OUTPUT: 25,
    M.MAVLINK_MSG_ID_SYS_STATUS: 10, M.MAVLINK_MSG_ID_GPS_RAW_INT: 10, M.MAVLINK_MSG_ID_EKF_STATUS_REPORT: 10,
    M.MAVLINK_MSG_ID_BATTERY_STATUS: 10, M.MAVLINK_MSG_ID_MISSION_CURRENT: 10,
    M.MAVLINK_MSG_ID_EXTENDED_SYS_STATE: 10, M.MAVLINK_MSG_ID_SYSTEM_TIME: 10, M.MAVLINK_MSG_ID_POWER_STATUS: 10,
    M.MAVLINK_MSG_ID_VIBRATION: 10, M.MAVLINK_MSG_ID_AHRS: 10, M.MAVLINK_MSG_ID_AHRS2: 10,
    M.MAVLINK_MSG_ID_HOME_POSITION: 1,
}

EKF_GOOD = (M.EKF_ATTITUDE | M.EKF_VELOCITY_HORIZ | M.EKF_VELOCITY_VERT | M.EKF_POS_HORIZ_REL
            | M.EKF_POS_HORIZ_ABS | M.EKF_POS_VERT_ABS | M.EKF_PRED_POS_HORIZ_REL | M.EKF_PRED_POS_HORIZ_ABS)
EKF_NO_GPS = M.EKF_ATTITUDE | M.EKF_VELOCITY_VERT | M.EKF_POS_VERT_ABS | M.EKF_CONST_POS_MODE

SENSORS = (M.MAV_SYS_STATUS_SENSOR_3D_GYRO | M.MAV_SYS_STATUS_SENSOR_3D_ACCEL
           | M.MAV_SYS_STATUS_SENSOR_ABSOLUTE_PRESSURE | M.MAV_SYS_STATUS_SENSOR_GPS | M.MAV_SYS_STATUS_SENSOR_BATTERY)
CAPABILITIES = (M.MAV_PROTOCOL_CAPABILITY_MISSION_INT | M.MAV_PROTOCOL_CAPABILITY_COMMAND_INT
                | M.MAV_PROTOCOL_CAPABILITY_MAVLINK2 | M.MAV_PROTOCOL_CAPABILITY_MISSION_FENCE
                | M.MAV_PROTOCOL_CAPABILITY_MISSION_RALLY | M.MAV_PROTOCOL_CAPABILITY_SET_POSITION_TARGET_GLOBAL_INT)


def _sys_status(sim: SimAutopilot, m: VehicleModel, mav: Any) -> Any:
    health = SENSORS if m.position_ok else SENSORS & ~M.MAV_SYS_STATUS_SENSOR_GPS
    return mav.sys_status_encode(SENSORS, SENSORS, health, 200, int(m.voltage * 1000),
                                 int(m.current_a * 100), int(m.remaining_pct), 0, 0, 0, 0, 0, 0)


def _battery_status(sim: SimAutopilot, m: VehicleModel, mav: Any) -> Any:
    cell = int(m.voltage / m.cfg.cells * 1000)
    cells = [cell] * m.cfg.cells + [65535] * (10 - m.cfg.cells)
    return mav.battery_status_encode(0, M.MAV_BATTERY_FUNCTION_ALL, M.MAV_BATTERY_TYPE_LIPO, 32767,
                                     cells, int(m.current_a * 100), int(m.consumed_mah), -1, int(m.remaining_pct))


def _global_position_int(sim: SimAutopilot, m: VehicleModel, mav: Any) -> Any:
    if m.t < m.cfg.gps_delay_s:
        return sim.personality.position_before_fix(sim, m, mav)
    # Velocities in cm/s, north, east and down; hdg in cdeg (ArduPilot: the vehicle's yaw).
    return mav.global_position_int_encode(
        sim.boot_ms(), round(m.lat * 1e7), round(m.lon * 1e7),
        int((m.alt + m.home_alt_msl()) * 1000), int(m.alt * 1000), int(m.vn * 100), int(m.ve * 100),
        int(-m.vz * 100), int(m.heading_deg * 100) % 36000)


def _gps_raw_int(sim: SimAutopilot, m: VehicleModel, mav: Any) -> Any:
    fix = m.gps_fix_type
    return mav.gps_raw_int_encode(int(wall() * 1e6), fix, round(m.lat * 1e7), round(m.lon * 1e7),
                                  int((m.alt + m.home_alt_msl()) * 1000), 90 if fix >= 3 else 9999,
                                  120 if fix >= 3 else 9999, int(m.ground_speed * 100), 0, 12 if fix >= 3 else 3)


def _home_position(sim: SimAutopilot, m: VehicleModel, mav: Any) -> Any:
    if m.home is None:
        return None
    lat, lon, alt = m.home
    return mav.home_position_encode(round(lat * 1e7), round(lon * 1e7), int(alt * 1000), 0, 0, 0,
                                    [1, 0, 0, 0], 0, 0, 0)


def _autopilot_version(sim: SimAutopilot, m: VehicleModel, mav: Any) -> Any:
    return mav.autopilot_version_encode(CAPABILITIES, sim.personality.flight_sw_version, 0, 0, 0,
                                        [0] * 8, [0] * 8, [0] * 8, 0, 0, 1)


def _boot_us(sim: SimAutopilot) -> int:
    return sim.boot_ms() * 1000


ENCODERS: dict[int, Encoder] = {
    M.MAVLINK_MSG_ID_HEARTBEAT: lambda sim, m, mav: sim.personality.heartbeat(m, mav),
    M.MAVLINK_MSG_ID_SYS_STATUS: _sys_status,
    M.MAVLINK_MSG_ID_BATTERY_STATUS: _battery_status,
    M.MAVLINK_MSG_ID_GLOBAL_POSITION_INT: _global_position_int,
    M.MAVLINK_MSG_ID_GPS_RAW_INT: _gps_raw_int,
    M.MAVLINK_MSG_ID_HOME_POSITION: _home_position,
    M.MAVLINK_MSG_ID_EXTENDED_SYS_STATE: lambda sim, m, mav: mav.extended_sys_state_encode(
        M.MAV_VTOL_STATE_UNDEFINED, m.landed_state),
    M.MAVLINK_MSG_ID_MISSION_CURRENT: lambda sim, m, mav: sim.personality.mission_current(m, mav),
    M.MAVLINK_MSG_ID_EKF_STATUS_REPORT: lambda sim, m, mav: mav.ekf_status_report_encode(
        EKF_GOOD if m.position_ok else EKF_NO_GPS, 0.1, 0.1, 0.1, 0.1, 0),
    M.MAVLINK_MSG_ID_ATTITUDE: lambda sim, m, mav: mav.attitude_encode(sim.boot_ms(), 0, 0, 0, 0, 0, 0),
    M.MAVLINK_MSG_ID_VFR_HUD: lambda sim, m, mav: mav.vfr_hud_encode(
        m.ground_speed, m.ground_speed, int(m.heading_deg) % 360, 50 if m.flying else 0, m.alt + m.home_alt_msl(),
        -m.vz if m.vz else 0.0),
    M.MAVLINK_MSG_ID_AUTOPILOT_VERSION: _autopilot_version,
    # What only ``--full-telemetry`` sends: plausible values, read by nobody but the load they make.
    M.MAVLINK_MSG_ID_LOCAL_POSITION_NED: lambda sim, m, mav: mav.local_position_ned_encode(
        sim.boot_ms(), 0.0, 0.0, -m.alt, 0.0, 0.0, m.vz),
    M.MAVLINK_MSG_ID_RAW_IMU: lambda sim, m, mav: mav.raw_imu_encode(
        _boot_us(sim), 0, 0, -1000, 0, 0, 0, 200, 50, 400, 0, 4500),
    M.MAVLINK_MSG_ID_SCALED_PRESSURE: lambda sim, m, mav: mav.scaled_pressure_encode(
        sim.boot_ms(), 1013.25 - m.alt * 0.12, 0.0, 2500, 0),
    M.MAVLINK_MSG_ID_SERVO_OUTPUT_RAW: lambda sim, m, mav: mav.servo_output_raw_encode(
        _boot_us(sim) & 0xFFFFFFFF, 0, *([1500 if m.armed else 1000] * 4), *([0] * 12)),
    M.MAVLINK_MSG_ID_RC_CHANNELS: lambda sim, m, mav: mav.rc_channels_encode(
        sim.boot_ms(), 8, *([1500] * 8), *([0] * 10), 255),
    M.MAVLINK_MSG_ID_NAV_CONTROLLER_OUTPUT: lambda sim, m, mav: mav.nav_controller_output_encode(
        0.0, 0.0, 0, 0, 0, 0.0, 0.0, 0.0),
    M.MAVLINK_MSG_ID_SYSTEM_TIME: lambda sim, m, mav: mav.system_time_encode(int(wall() * 1e6), sim.boot_ms()),
    M.MAVLINK_MSG_ID_POWER_STATUS: lambda sim, m, mav: mav.power_status_encode(5000, 0, 0),
    M.MAVLINK_MSG_ID_VIBRATION: lambda sim, m, mav: mav.vibration_encode(_boot_us(sim), 0.1, 0.1, 0.1, 0, 0, 0),
    M.MAVLINK_MSG_ID_AHRS: lambda sim, m, mav: mav.ahrs_encode(0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0),
    M.MAVLINK_MSG_ID_AHRS2: lambda sim, m, mav: mav.ahrs2_encode(
        0.0, 0.0, 0.0, m.alt + m.home_alt_msl(), round(m.lat * 1e7), round(m.lon * 1e7)),
}
