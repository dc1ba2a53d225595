name: Campus do Vale field, three aircraft
description: >
  The field survey (missions/grid.yaml: a lawn-mower over field.kml at 40 m,
  photos by distance) split in three bands of whole transects, one per
  aircraft, of about equal flight time; each takes off a few metres from the
  others and lands at its own home.
mission: grid.yaml
vehicles:
  - name: alpha
    connection: udpin:0.0.0.0:14551
    sysid: 1
    home: [-30.0720, -51.1200, 70]
  - name: bravo
    connection: udpin:0.0.0.0:14552
    sysid: 2
    home: [-30.07200, -51.11990, 70]
  - name: charlie
    connection: udpin:0.0.0.0:14553
    sysid: 3
    home: [-30.07200, -51.11980, 70]
work:
  survey:
    area: {file: field.kml}
    altitude_m: 40
    camera: {sensor_width_mm: 13.2, sensor_height_mm: 8.8, image_width_px: 5472, image_height_px: 3648,
             focal_length_mm: 8.8}
    front_overlap_pct: 70
    side_overlap_pct: 70
    angle_deg: 0
    turnaround_m: 10
separation:
  layer_m: 5
  horizontal_m: 15
