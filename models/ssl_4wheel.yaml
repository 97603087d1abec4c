# A four-wheel RoboCup Small Size League style robot (not a specific team's robot; an illustrative,
# physically consistent set of numbers). Sources:
#   motor: maxon EC 45 flat, 50 W, 24 V winding (brushless, Hall sensors), catalogue data sheet
#     (maxon programme, "EC 45 flat 43.5 mm, brushless, 50 Watt", 24 V column): terminal resistance
#     0.942 ohm, torque constant 36.0 mNm/A, speed constant 265 rpm/V (k_E = 60 / (2 pi 265) = 0.0360 V s/rad),
#     rotor inertia 135 g cm^2, no-load speed 6250 rpm at 238 mA no-load current.
#   geometry and mass: SSL rules (robot diameter at most 0.18 m -> body radius 0.09 m); mass and wheel
#     layout typical of SSL robots (front wheels at +-55 deg, rear at +-135 deg from the forward x axis).
#   gear ratio: a design choice, giving a no-load top speed u r = 3.96 m/s (SSL robots: 2-4 m/s in practice).
# Derived (python -c "from planner.problem import load_robot; ..."): wheel speed limit u = 146.8 rad/s
# (u r = 3.96 m/s), traction limit mu m g / 4 = 3.68 N per wheel, stall force per wheel 153 N (traction-bound).
name: SSL-style four-wheel robot
body:   {mass: 2.5,                 # m [kg]: SSL robots weigh 2.2-2.8 kg (estimate)
         inertia: 1.0e-2,           # J [kg m^2]: uniform disc 0.5 m R^2 = 0.5 * 2.5 * 0.09^2 = 1.01e-2 (estimate)
         wheel_distance: 0.08,      # L [m]: contact points 80 mm from the centre (inside the 90 mm radius)
         radius: 0.09}              # footprint radius [m]: SSL maximum diameter 0.18 m
wheel:  {radius: 0.027,             # r [m]: 54 mm omni wheel
         inertia: 1.5e-5,           # J_L [kg m^2]: a ~40 g wheel as a solid disc, 0.5 * 0.04 * 0.027^2 = 1.46e-5 (estimate)
         damping: 0.0}              # c_L [N m s]: gear and bearing losses neglected (as the paper)
wheels:                             # contact points [deg, from the body x axis]; drive tangential (angle + 90)
  - {angle_deg: 55}                 # front left
  - {angle_deg: 135}                # rear left
  - {angle_deg: 225}                # rear right
  - {angle_deg: 305}                # front right
motor:  {inertia: 1.35e-5,          # J_m [kg m^2]: data sheet rotor inertia 135 g cm^2
         damping: 1.31e-5,          # c_m [N m s]: no-load friction k_M I_0 / w_0 = 0.036 * 0.238 / 654.5 (data sheet)
         gear_ratio: 4.5,           # n: design choice (see above); internal spur gear, e.g. 18:81
         resistance: 0.942,         # R [ohm]: data sheet terminal resistance phase to phase
         torque_constant: 0.036,    # k_M [N m/A]: data sheet 36.0 mNm/A
         back_emf_constant: 0.036,  # k_E [V s/rad]: from the speed constant 265 rpm/V (= k_M in SI units)
         voltage_max: 24.0}         # e [V]: nominal voltage
ground: {friction: 0.6,             # mu: rubber omni-wheel rollers on SSL carpet (estimate, 0.5-0.8 range)
         gravity: 9.81}             # g [m/s^2]
