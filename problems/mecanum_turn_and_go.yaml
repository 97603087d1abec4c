name: mecanum_turn_and_go
description: >-
  The four-wheel mecanum robot drives 2 m forward and 0.8 m to the left while turning a quarter turn,
  from rest to rest.
robot: ../models/mecanum_4wheel.yaml
start: {x: 0.0, y: 0.0, phi: 0.0}
goal:  {x: 2.0, y: 0.8, phi_deg: 90.0}
expect: {status: verified}
