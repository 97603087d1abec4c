name: hard_large_rotation
description: >-
  A large rotation - more than a full turn (7 rad = 401 deg) while moving 1 m, rest to rest; the
  heading must not be wrapped to (-pi, pi].
robot: ../models/ou_phase6.yaml
start: {x: 0.0, y: 0.0, phi: 0.0}
goal:  {x: 1.0, y: 0.0, phi: 7.0}
expect: {status: verified}
