name: Campus do Vale survey
description: >
  Ten PoIs in two legs east of the UFRGS Campus do Vale field, Porto Alegre
  (about 1 km of flight), at 40 m, then home.
tree: ../trees/survey.yaml
pois:
  file: path.poi
  format: float64
connection:
  url: /dev/ttyAMA0
  baud: 921600
  link_timeout_s: 3
  connect_timeout_s: 30
tick_hz: 10
parameters:
  altitude_m: 40
  end: rtl
  battery_low_pct: 25
  battery_critical_pct: 10
  max_distance_m: 800
  max_altitude_m: 120
  link_lost_exit_s: 60
