description: >
  Emergency branches, highest priority first. Each fires at most once and
  then holds the tree until the vehicle is on the ground and disarmed. After
  them, LinkResync holds the mission for a moment after a link outage. Each
  guard is named for its branch, which its condition declares. Parameters
  say no type or default: they take those of the ports they feed.
parameters:
  link_lost_exit_s: {doc: end the run (exit 3) when the link is lost this long}
  allowed_modes: {doc: modes the autopilot may enter by itself}
  battery_critical_pct: {doc: land below this remaining charge (0 disables)}
  battery_critical_v: {doc: land below this voltage held for the debounce (0 disables)}
  battery_low_pct: {doc: return below this remaining charge (0 disables)}
  battery_low_v: {doc: return below this voltage held for the debounce (0 disables)}
  battery_debounce_s: {doc: how long a low voltage must last}
  max_distance_m: {doc: geofence radius from home (0 disables)}
  max_altitude_m: {doc: geofence ceiling above home (0 disables)}
root:
  selector:
    name: Emergencies
    memory: false
    children:
      - LinkLost: {link_lost_exit_s: $link_lost_exit_s}
      - guard:
          condition: {PilotOverride: {also_allowed: $allowed_modes}}
          child:
            WaitLanded:
              name: Watch until landed
              until_disarmed: true
              report: true
              timeout_s: 0
              battery_low_pct: $battery_low_pct
              battery_critical_pct: $battery_critical_pct
      # Another ground station's mission on board: handed off as to a pilot, the landing watched.
      - guard:
          condition: MissionReplaced
          child:
            WaitLanded:
              name: Watch the replaced mission until landed
              until_disarmed: true
              report: true
              timeout_s: 0
              battery_low_pct: $battery_low_pct
              battery_critical_pct: $battery_critical_pct
      - guard:
          condition:
            BatteryCritical:
              remaining_pct: $battery_critical_pct
              voltage_v: $battery_critical_v
              debounce_s: $battery_debounce_s
          child: LandNow
      - guard:
          condition:
            BatteryLow:
              remaining_pct: $battery_low_pct
              voltage_v: $battery_low_v
              debounce_s: $battery_debounce_s
          child: ReturnToLaunch
      - guard:
          condition:
            GeofenceBreach: {max_distance_m: $max_distance_m, max_altitude_m: $max_altitude_m}
          child: ReturnToLaunch
      # Last: after a link outage the branches above act at once on what came back; this holds the mission
      # until its telemetry is in step again.
      - LinkResync
