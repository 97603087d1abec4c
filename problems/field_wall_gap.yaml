name: field_wall_gap
description: >-
  A wall across the field with a gap: two convex polygons (a trapezoid listed counter-clockwise and a
  rectangle listed clockwise) span the keep-in rectangle at x = 0 except for a 0.4 m gap at y = 0.2..0.6
  (4.4 footprint radii of the four-wheel robot), which the robot must pass through going from
  (-1.2, -0.5) to (1.2, -0.5), rest to rest. Tests polygon obstacles of either orientation.
robot: ../models/ssl_4wheel.yaml
start: {x: -1.2, y: -0.5, phi: 0.0}
goal:  {x: 1.2, y: -0.5, phi: 0.0}
obstacles:
  - {polygon: [[-0.1, -1.3], [0.1, -1.3], [0.15, 0.2], [-0.15, 0.2]]}   # lower wall, counter-clockwise
  - {polygon: [[-0.1, 1.3], [0.1, 1.3], [0.1, 0.6], [-0.1, 0.6]]}       # upper wall, clockwise
keep_in: {polygon: [[-1.6, -1.2], [1.6, -1.2], [1.6, 1.2], [-1.6, 1.2]]}
expect: {status: verified}
