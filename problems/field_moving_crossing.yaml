name: field_moving_crossing
description: >-
  A moving obstacle: the four-wheel robot crosses 3 m while a disc of radius 0.09 m (an opponent,
  predicted at constant velocity) crosses its straight way at 1.2 m/s. Planned without the disc's
  motion, the plan would be hit; the clearance rows use the disc's position at each mesh point's
  time and the check measures it where the disc stands at every re-simulated time.
robot: ../models/ssl_4wheel.yaml
start: {x: 0.0, y: 0.0, phi: 0.0}
goal:  {x: 3.0, y: 0.0, phi: 0.0}
obstacles:
  - {circle: {x: 1.5, y: -1.0, radius: 0.09}, velocity: {x: 0.0, y: 1.2}}
  - {circle: {x: 2.4, y: 1.2, radius: 0.09}, velocity: {x: -0.4, y: -1.0}, until_s: 1.0}
expect: {status: verified}
