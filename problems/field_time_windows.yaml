name: field_time_windows
description: >-
  Time windows: the four-wheel robot stops at (0, 0.6) facing 90 deg no earlier than 2 s after the
  start (its fastest arrival is about 1.1 s: the window binds and the plan arrives at 2 s exactly),
  passes (0.6, 0.3) at 0.8 m/s heading -30 deg, and must be at rest at (1.2, 0) facing 180 deg by
  4 s (the cones, more cautious than the full model, need 3.54 s).
robot: ../models/ssl_4wheel.yaml
start: {x: -1.0, y: 0.0, phi: 0.0}
goal:  {x: 1.2, y: 0.0, phi_deg: 180.0, not_after_s: 4.0}
waypoints:
  - {x: 0.0, y: 0.6, phi_deg: 90.0, stop: true, not_before_s: 2.0}
  - {x: 0.6, y: 0.3, speed: 0.8, heading_deg: -30.0, tolerance: 0.05}
expect: {status: verified}
