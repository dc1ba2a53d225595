description: >
  Emergency branches, highest priority first. Each fires at most once and
  then holds the tree until the vehicle is on the ground and disarmed.
parameters:
  link_lost_exit_s: {type: float, default: 60, doc: end the run (exit 3) when the link is lost this long}
  allowed_modes: {type: list, default: [], doc: modes the autopilot may enter by itself}
  battery_critical_pct: {type: float, default: 10}
  battery_critical_v: {type: float, default: 0, doc: 0 disables the voltage threshold}
  battery_low_pct: {type: float, default: 25}
  battery_low_v: {type: float, default: 0}
  battery_debounce_s: {type: float, default: 2}
  max_distance_m: {type: float, default: 0, doc: 0 disables}
  max_altitude_m: {type: float, default: 0, doc: 0 disables}
root:
  selector:
    name: Emergencies
    memory: false
    children:
      - LinkLost: {link_lost_exit_s: $link_lost_exit_s}
      - guard:
          name: pilot_override
          condition: {PilotOverride: {also_allowed: $allowed_modes}}
          child:
            WatchUntilLanded:
              battery_low_pct: $battery_low_pct
              battery_critical_pct: $battery_critical_pct
      - guard:
          name: battery_critical
          condition:
            BatteryCritical:
              remaining_pct: $battery_critical_pct
              voltage_v: $battery_critical_v
              debounce_s: $battery_debounce_s
          child: LandNow
      - guard:
          name: battery_low
          condition:
            BatteryLow:
              remaining_pct: $battery_low_pct
              voltage_v: $battery_low_v
              debounce_s: $battery_debounce_s
          child: ReturnToLaunch
      - guard:
          name: geofence
          condition:
            GeofenceBreach: {max_distance_m: $max_distance_m, max_altitude_m: $max_altitude_m}
          child: ReturnToLaunch
