# A three-wheel robot with uneven wheel spacing (gaps 150, 90 and 120 deg) and one wheel set further
# out, built from the paper's drive train: wheel, motor, gearbox and floor are those of the Ohio
# University Phase VI robot (Table I of Wu, Williams & Lew 2006, as models/ou_phase6.yaml); the chassis
# (mass, inertia, wheel placement) is an illustrative variant.
# Derived (python -c "from planner.problem import load_robot; ..."): wheel speed limit u = 59.00 rad/s
# (u r = 1.18 m/s, as the paper's), traction limit mu m g / 3 = 2.04 N per wheel.
name: uneven three-wheel robot
body:   {mass: 2.5,                 # m [kg]: the paper's 2.36 kg plus a longer wheel bracket (estimate)
         inertia: 5.5e-3,           # J [kg m^2]: the paper's 4.6e-3 scaled by mass and the wider wheel base (estimate)
         wheel_distance: 0.07}      # L [m]: the paper's, for wheels without their own distance
wheel:  {radius: 0.02, inertia: 8.0e-5, damping: 0.0}                # r [m], J_L [kg m^2], c_L [N m s] (Table I)
wheels:                             # contact points [deg, from the body x axis]; drive tangential (angle + 90)
  - {angle_deg: 0}                  # front, at 0.07 m
  - {angle_deg: 150}                # rear left, at 0.07 m
  - {angle_deg: 240, distance: 0.085}   # rear right, set 15 mm further out [m]
motor:  {inertia: 2.7e-7, damping: 5.0e-8, gear_ratio: 14,           # J_m [kg m^2], c_m [N m s], n (Table I)
         resistance: 8.71, torque_constant: 0.0156,                  # R [ohm], k_M [N m/A] (Table I)
         back_emf_constant: 0.0145, voltage_max: 12.0}               # k_E [V s/rad], e [V] (Table I)
ground: {friction: 0.25, gravity: 9.81}                              # mu (the paper's floor), g [m/s^2]
