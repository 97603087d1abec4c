# A four-wheel mecanum robot: a goBILDA Strafer-style FTC chassis with four goBILDA 5203 Series Yellow
# Jacket planetary gear motors (19.2:1, 312 rpm) and 96 mm mecanum wheels. Sources:
#   motor: goBILDA 5203-2402-0019 product page and data sheet (12 V nominal): gear ratio 19.2:1, no-load
#     speed 312 rpm at the output shaft, no-load current 0.25 A, stall current 9.2 A, stall torque
#     24.3 kg cm at the output shaft. Derived: R = 12 V / 9.2 A = 1.304 ohm; k_M = 24.3 * 0.0980665 N m /
#     (19.2 * 9.2 A) = 0.01349 N m/A (the gearbox's losses included, so k_M < k_E); k_E = (12 - 1.304 *
#     0.25) V / (312 * 19.2 rpm = 627.3 rad/s) = 0.01861 V s/rad; no-load friction c_m = k_M I_0 / w_0
#     = 0.01349 * 0.25 / 627.3 = 5.4e-6 N m s.
#   wheels: goBILDA 96 mm mecanum wheels (r = 0.048 m), rollers at 45 deg to the axle, mounted in the
#     usual "X" pattern (seen from above, the rollers touching the floor point at the centre).
#   chassis: wheelbase 336 mm and track 400 mm (axle to axle, contact point to contact point; a typical
#     Strafer build, not measured on one), 432 mm x 360 mm frame. Mass 10 kg (an FTC robot with its
#     mechanisms; estimate); inertia of a uniform 0.432 m x 0.36 m plate, m (a^2 + b^2) / 12 = 0.263 kg m^2.
#   rotor inertia: not published; 5e-6 kg m^2, typical of a 36 mm brushed can motor (estimate).
#   friction: 0.7, rubber rollers on FTC foam tiles (estimate).
# Wheels at the corners (lx, ly) = (0.168, 0.200) m: angle atan2(0.2, 0.168) = 49.97 deg, distance
# 0.2612 m; each drives along the body x axis (drive_deg 0) and the rollers alternate -45 / +45, so that
# r w = vx -+ vy -+ (lx + ly) omega (the textbook mecanum kinematics).
name: goBILDA-style four-wheel mecanum robot
body:   {mass: 10.0,                 # m [kg] (estimate)
         inertia: 0.263,             # J [kg m^2]: uniform plate (estimate)
         radius: 0.281}              # footprint [m]: half the frame's diagonal, hypot(0.216, 0.180)
wheel:  {radius: 0.048,              # r [m]: 96 mm mecanum wheel
         inertia: 2.3e-4,            # J_L [kg m^2]: a ~0.2 kg wheel as a disc, 0.5 * 0.2 * 0.048^2 (estimate)
         damping: 0.0}               # c_L [N m s]: neglected
wheels:
  - {angle_deg: 49.97, distance: 0.2612, drive_deg: 0, roller_deg: -45}    # front left
  - {angle_deg: 130.03, distance: 0.2612, drive_deg: 0, roller_deg: 45}    # rear left
  - {angle_deg: 229.97, distance: 0.2612, drive_deg: 0, roller_deg: -45}   # rear right
  - {angle_deg: 310.03, distance: 0.2612, drive_deg: 0, roller_deg: 45}    # front right
motor:  {inertia: 5.0e-6,            # J_m [kg m^2] (estimate, see above)
         damping: 5.4e-6,            # c_m [N m s]: from the no-load current (data sheet)
         gear_ratio: 19.2,           # n (data sheet)
         resistance: 1.304,          # R [ohm]: 12 V / stall current 9.2 A (data sheet)
         torque_constant: 0.01349,   # k_M [N m/A]: stall torque / (n * stall current) (data sheet)
         back_emf_constant: 0.01861, # k_E [V s/rad]: from the no-load speed (data sheet)
         voltage_max: 12.0}          # e [V]: nominal battery
ground: {friction: 0.7,              # mu (estimate)
         gravity: 9.81}              # g [m/s^2]
