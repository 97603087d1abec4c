name: field_benchmark
description: >-
  Benchmark field: the four-wheel robot crosses a 6 m x 4 m keep-in rectangle from (-2.5, -1.5) to
  (2.5, -1.0), rest to rest, zigzagging through three pass-through waypoints (about 10 m in all), past
  five circular obstacles of radius 0.15-0.25 m: four sit on the straight legs between consecutive
  points, one (0, 1) off the path; every gap is at least 0.6 m.
robot: ../models/ssl_4wheel.yaml
start: {x: -2.5, y: -1.5, phi: 0.0}
goal:  {x: 2.5, y: -1.0, phi_deg: 90.0}
waypoints:
  - {x: -1.5, y: 1.0}
  - {x: 0.0, y: -1.0}
  - {x: 1.5, y: 1.0}
obstacles:
  - {circle: {x: -2.0, y: -0.25, radius: 0.2}}    # on the leg start -> waypoints[0]
  - {circle: {x: -0.75, y: 0.0, radius: 0.25}}    # on waypoints[0] -> waypoints[1]
  - {circle: {x: 0.75, y: 0.0, radius: 0.15}}     # on waypoints[1] -> waypoints[2]
  - {circle: {x: 2.0, y: 0.0, radius: 0.2}}       # on waypoints[2] -> goal
  - {circle: {x: 0.0, y: 1.0, radius: 0.18}}      # off the path
keep_in: {polygon: [[-3, -2], [3, -2], [3, 2], [-3, 2]]}
expect: {status: verified}
