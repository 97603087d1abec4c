name: circle
description: Section 2.3 tracking example, eq. (24) - a 0.3 m circle about (0.5, 0.5) at 1 rad/s from A = (0.8, 0.5), constant heading 2 pi/3 (Figure 5)
robot: ../models/ou_phase6.yaml
reference: {kind: circle, center: [0.5, 0.5], radius: 0.3, rate: 1.0, phi: 2.0943951023931953}
