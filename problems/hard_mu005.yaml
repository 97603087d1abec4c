name: hard_mu005
description: >-
  A slippery floor, mu = 0.05: the No-Slip Cone's D' falls to 0.245 m/s^2, traction binds,
  2 m diagonal rest to rest.
robot: ../models/ou_phase6_mu005.yaml
start: {x: 0.0, y: 0.0, phi: 0.0}
goal:  {x: 1.4, y: 1.4, phi: 0.0}
expect: {status: verified}
