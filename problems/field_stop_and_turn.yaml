name: field_stop_and_turn
description: >-
  Waypoint boundary conditions: the four-wheel robot starts at rest facing 0, must come to rest at
  (0, 0.6) facing 90 deg (stop: true, phi_deg), then pass within 5 cm of (0.6, 0.3) at 0.8 m/s heading
  -30 deg (a fixed velocity, heading free), and end at rest at (1.2, 0) facing 180 deg. Tests stop,
  phi_deg, speed/heading_deg and tolerance of waypoints (three segments).
robot: ../models/ssl_4wheel.yaml
start: {x: -1.0, y: 0.0, phi: 0.0}
goal:  {x: 1.2, y: 0.0, phi_deg: 180.0}
waypoints:
  - {x: 0.0, y: 0.6, phi_deg: 90.0, stop: true}
  - {x: 0.6, y: 0.3, speed: 0.8, heading_deg: -30.0, tolerance: 0.05}
expect: {status: verified}
