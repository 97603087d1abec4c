name: hard_goal_speed_near_cone
description: >-
  Arrive at 0.99 of the Velocity Cone's D' (1.1682 m/s) along a facet normal of the hexagon at
  the goal heading (body +y at phi = 30 deg, world heading 120 deg), from rest, turning 30 deg.
robot: ../models/ou_phase6.yaml
start: {x: 0.0, y: 0.0, phi: 0.0}
goal:  {x: -1.0, y: 1.5, phi_deg: 30.0, speed: 1.1681942, heading_deg: 120.0}
expect: {status: verified}
