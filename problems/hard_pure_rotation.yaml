name: hard_pure_rotation
description: A zero-length move - turn on the spot by 90 deg, rest to rest.
robot: ../models/ou_phase6.yaml
start: {x: 0.3, y: -0.2, phi: 0.0}
goal:  {x: 0.3, y: -0.2, phi_deg: 90.0}
expect: {status: verified}
