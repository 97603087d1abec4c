name: table3
description: Section 6.1 simulation case study (Table III)
robot: ../models/ou_phase6.yaml
start: {x: -1.2, y: -1.5, phi: 0.0, speed: 0.2, heading: 0.17453292519943295, omega: 0.0}
goal:  {x: 1.8, y: 2.0, phi: 0.0, speed: 0.3, heading: 0.3490658503988659, omega: 0.0}
baseline: {kind: cubic, v_max: 0.8, a_max: 1.2}
expect: {status: verified}
