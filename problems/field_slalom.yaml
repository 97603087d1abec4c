name: field_slalom
description: >-
  Slalom, rest to rest: the four-wheel robot (footprint radius 0.09 m) crosses 3.6 m along a 1.6 m wide
  keep-in lane past three circles of radius 0.4 m that touch the lane's walls on alternate sides, so the
  straight line is blocked and it must weave through the 0.8 m gaps (above, below, above). Tests circle
  obstacles with a keep_in rectangle.
robot: ../models/ssl_4wheel.yaml
start: {x: -1.8, y: 0.0, phi: 0.0}
goal:  {x: 1.8, y: 0.0, phi: 0.0}
obstacles:
  - {circle: {x: -0.9, y: -0.4, radius: 0.4}}   # touches the lower wall: pass above
  - {circle: {x: 0.0, y: 0.4, radius: 0.4}}     # touches the upper wall: pass below
  - {circle: {x: 0.9, y: -0.4, radius: 0.4}}    # touches the lower wall: pass above
keep_in: {polygon: [[-2.2, -0.8], [2.2, -0.8], [2.2, 0.8], [-2.2, 0.8]]}
expect: {status: verified}
