name: ssl4_turn_and_go
description: >-
  The four-wheel SSL-style robot turns by 90 deg while moving 1.6 m, from rest to 0.4 m/s along
  world x (at the goal heading the velocity points along the body's -y axis).
robot: ../models/ssl_4wheel.yaml
start: {x: 0.0, y: 0.0, phi: 0.0}
goal:  {x: 1.5, y: 0.5, phi_deg: 90.0, speed: 0.4, heading_deg: 0.0}
expect: {status: verified}
