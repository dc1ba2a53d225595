name: delivery
description: Three PoIs near the simulator's home; the payload goes when drop_zone_clear is set.
tree: ../trees/delivery.yaml
pois:
  - [-30.0712, -51.1195]
  - {lat: -30.0705, lon: -51.1210, name: drop zone}
  - [-30.0716, -51.1214]
parameters:
  altitude_m: 30
  servo: 9
  pwm: 1900
connection:
  url: /dev/ttyAMA0
  baud: 921600
