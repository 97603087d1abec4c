name: hard_infeasible_goal_speed
description: >-
  Goal speed 1.1 m/s along a facet normal of the velocity hexagon (0.932 of the Velocity Cone's
  D' = 1.18 m/s) with 10 % of the wheel-speed limit kept in reserve: the goal lies outside the
  cone the planner may use (0.9 D'), so it is rejected before any solve (bench skips it). The
  cubic baseline, which ignores planning margins, still exists.
robot: ../models/ou_phase6.yaml
start: {x: 0.0, y: 0.0, phi: 0.0}
goal:  {x: 2.0, y: 0.0, phi: 0.0, speed: 1.1, heading_deg: 90.0}
planner: {margins: {wheel_speed: 0.1}}
expect: {status: infeasible}
