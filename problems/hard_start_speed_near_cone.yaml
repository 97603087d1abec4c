name: hard_start_speed_near_cone
description: >-
  Start at 0.99 of the Velocity Cone's D' (1.1682 of 1.1800 m/s) along a facet normal of the
  velocity hexagon (body +y at phi = 0, where the exact polytope's limit equals D'), goal at rest
  off to the side: the plan must turn the velocity without a wheel exceeding its speed limit.
robot: ../models/ou_phase6.yaml
start: {x: 0.0, y: 0.0, phi: 0.0, speed: 1.1681942, heading_deg: 90.0}
goal:  {x: 1.5, y: 1.0, phi: 0.0}
expect: {status: verified}
