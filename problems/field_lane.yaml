name: field_lane
description: >-
  A lane: the paper's three-wheel robot (footprint radius 0.09 m, D' about 1.2 m/s) drives 3 m along a
  0.5 m wide keep-in rectangle tilted by 30 deg, rest to rest, turning from 0 to 30 deg, through a
  waypoint at the middle; the first half limits the turn rate to 1 rad/s and the second half is a slow
  zone (max_speed 0.4 m/s). Tests a rotated keep_in polygon and per-segment max_speed and max_omega.
robot: ../models/ou_phase6.yaml
start: {x: -1.3, y: -0.75, phi: 0.0}
goal:  {x: 1.3, y: 0.75, phi_deg: 30.0}
waypoints:
  - {x: 0.0, y: 0.0}
keep_in: {polygon: [[-1.348, -1.067], [1.598, 0.633], [1.348, 1.067], [-1.598, -0.633]]}
segments:
  - {index: 0, max_omega: 1.0}
  - {index: 1, max_speed: 0.4}
expect: {status: verified}
