name: Campus do Vale field survey
description: >
  A lawn-mower grid over the field east of home (about 125 x 100 m, from a
  Google Earth polygon), at 40 m with a 1-inch camera's footprint and 70 %
  overlaps, photos by distance, then home.
tree: ../trees/survey.yaml
pois:
  survey:
    area: {file: field.kml}
    altitude_m: 40
    camera: {sensor_width_mm: 13.2, sensor_height_mm: 8.8, image_width_px: 5472, image_height_px: 3648,
             focal_length_mm: 8.8}
    front_overlap_pct: 70
    side_overlap_pct: 70
    angle_deg: 0
    turnaround_m: 10
connection:
  url: /dev/ttyAMA0
  baud: 921600
parameters:
  altitude_m: 40
  end: rtl
  max_distance_m: 500
  max_altitude_m: 120
