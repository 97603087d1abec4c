name: hard_no_motion
description: Start equals goal, at rest - nothing to do; the planner must return T = 0, verified.
robot: ../models/ou_phase6.yaml
start: {x: 0.5, y: 0.5, phi: 1.0}
goal:  {x: 0.5, y: 0.5, phi: 1.0}
expect: {status: verified}
