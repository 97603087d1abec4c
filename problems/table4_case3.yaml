name: table4_case3
description: Section 6.2 experiment, Table IV case 3 (trapezoid, v_max 1.0 m/s, a_max 1.5 m/s^2)
robot: ../models/ou_phase6.yaml
start: {x: 0.95, y: 0.05, phi: 0.5235987755982988}    # phi = pi/6, at rest
goal:  {x: 0.05, y: 0.9, phi: 0.5235987755982988}
baseline: {kind: trapezoid, v_max: 1.0, a_max: 1.5}
expect: {status: verified}
