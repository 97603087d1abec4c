name: hard_long_move
description: A very long move - 20 m along x, rest to rest (mostly cruising at the speed limit).
robot: ../models/ou_phase6.yaml
start: {x: 0.0, y: 0.0, phi: 0.0}
goal:  {x: 20.0, y: 0.0, phi: 0.0}
expect: {status: verified}
