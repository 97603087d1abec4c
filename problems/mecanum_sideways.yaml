name: mecanum_sideways
description: >-
  The four-wheel mecanum robot strafes 1.5 m to its left from rest to rest, heading fixed at 0: the move
  where a mecanum drive differs most from an omni drive (every wheel's rollers take the force at 45 deg).
robot: ../models/mecanum_4wheel.yaml
start: {x: 0.0, y: 0.0, phi: 0.0}
goal:  {x: 0.0, y: 1.5, phi: 0.0}
expect: {status: verified}
