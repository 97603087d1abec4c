name: uneven3_rotate
description: >-
  The unevenly spaced three-wheel robot turns half a turn (pi rad) while moving 0.5 m, rest to rest:
  with one wheel further out, turning on the spot also pushes the centre unless the wheels compensate.
robot: ../models/uneven_3wheel.yaml
start: {x: 0.0, y: 0.0, phi: 0.0}
goal:  {x: 0.5, y: 0.0, phi: 3.141592653589793}
expect: {status: verified}
