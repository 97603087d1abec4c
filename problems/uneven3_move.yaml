name: uneven3_move
description: >-
  The unevenly spaced three-wheel robot moves 2.1 m diagonally at a fixed heading, from 0.2 m/s to
  0.2 m/s (a sixth of u r = 1.18 m/s); its asymmetric wheel layout makes the velocity polytope lopsided.
robot: ../models/uneven_3wheel.yaml
start: {x: -0.8, y: -0.5, phi: 0.0, speed: 0.2, heading_deg: 0.0}
goal:  {x: 0.9, y: 0.7, phi: 0.0, speed: 0.2, heading_deg: 45.0}
expect: {status: verified}
