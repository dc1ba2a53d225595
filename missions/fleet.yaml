name: Campus do Vale, three aircraft
description: >
  The flagship survey's ten PoIs (missions/path.poi) split over three aircraft
  taking off a few metres apart on the Campus do Vale field, each transiting at
  its own altitude layer (40, 45 and 50 m) and landing at its own home.
mission: survey.yaml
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
    parameters: {endurance_min: 12}
work:
  file: path.poi
  format: float64
allocation:
  objective: makespan
  time_limit_s: 1            # ten PoIs: the search has settled well before
separation:
  layer_m: 5
  horizontal_m: 15
lost_after_s: 10
