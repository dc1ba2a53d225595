name: Campus do Vale inspection
description: >
  The same stages as the survey: hover 5 s and take a photo at each of four
  PoIs, then land at the last one.
tree: ../trees/survey.yaml
pois:
  - [-30.07230, -51.11960]
  - [-30.07260, -51.11900]
  - {lat: -30.07290, lon: -51.11840, photo: true}
  - [-30.07320, -51.11780]
connection:
  url: /dev/ttyAMA0
  baud: 921600
parameters:
  altitude_m: 25
  hold_s: 5
  photo: true
  end: land
  max_distance_m: 500
  max_altitude_m: 60
