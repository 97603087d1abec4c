name: hard_goal_heading_free
description: Goal heading left to the optimizer (phi free), moving start, rest at the goal.
robot: ../models/ou_phase6.yaml
start: {x: -1.0, y: -1.0, phi: 0.5, speed: 0.4, heading_deg: 45.0}
goal:  {x: 1.5, y: 0.5, phi: free}
expect: {status: verified}
