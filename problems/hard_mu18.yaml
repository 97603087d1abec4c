name: hard_mu18
description: >-
  A grippy floor, mu = 1.8: the No-Slip Cone's D' (8.83 m/s^2) exceeds the Dynamics Cone's
  (7.89 m/s^2), so the voltage limit binds and traction stays below its limit: a sprint from rest
  to 1.1 m/s over 0.25 m (no braking from speed: when braking, the back-EMF adds to the motor
  torque and traction binds even at mu = 1.8).
robot: ../models/ou_phase6_mu18.yaml
start: {x: 0.0, y: 0.0, phi: 0.0}
goal:  {x: 0.25, y: 0.0, phi: 0.0, speed: 1.1, heading: 0.0}
expect: {status: verified}
