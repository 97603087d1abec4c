name: ssl4_cross
description: >-
  The four-wheel SSL-style robot crosses 2.6 m diagonally, from 0.8 m/s to 0.5 m/s (about a fifth of
  its Velocity Cone's D' = u r = 3.96 m/s), heading fixed at 0.
robot: ../models/ssl_4wheel.yaml
start: {x: -1.2, y: -0.8, phi: 0.0, speed: 0.8, heading_deg: 30.0}
goal:  {x: 1.0, y: 0.6, phi: 0.0, speed: 0.5, heading_deg: 20.0}
expect: {status: verified}
