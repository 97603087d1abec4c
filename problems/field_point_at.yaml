name: field_point_at
description: >-
  Facing a point: the paper's three-wheel robot starts at rest facing 0, reaches (0, -0.5) facing the
  point (0, 1) (free velocity there), then drives sideways 1 m to (1, -0.5) with its body x axis kept
  within 5 deg of the direction to (0, 1) (the bearing turns from 90 to about 124 deg); the goal heading
  is free, the goal at rest. Tests a segment's point_at.
robot: ../models/ou_phase6.yaml
start: {x: -1.0, y: -0.5, phi: 0.0}
goal:  {x: 1.0, y: -0.5, phi: free}
waypoints:
  - {x: 0.0, y: -0.5}
segments:
  - {index: 1, point_at: {x: 0.0, y: 1.0, tolerance_deg: 5.0}}
expect: {status: verified}
