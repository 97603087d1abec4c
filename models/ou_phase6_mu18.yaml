# Ohio University Phase VI robot (Table I of Wu, Williams & Lew 2006) with the friction changed to mu = 1.8
# (a grippy floor: the No-Slip D' = mu g/2 = 8.83 m/s^2 exceeds the Dynamics D' = 7.89 m/s^2, so the voltage
# limit binds before traction); everything else as ou_phase6.yaml.
name: Ohio University Phase VI RoboCup robot, mu = 1.8
body:   {mass: 2.36, inertia: 4.6e-3, wheel_distance: 0.07}          # m [kg], J [kg m^2], L [m]
wheel:  {radius: 0.02, inertia: 8.0e-5, damping: 0.0}                # r [m], J_L [kg m^2], c_L [N m s]
motor:  {inertia: 2.7e-7, damping: 5.0e-8, gear_ratio: 14,           # J_m [kg m^2], c_m [N m s], n
         resistance: 8.71, torque_constant: 0.0156,                  # R [ohm] (k_lr = 1/R), k_M [N m/A]
         back_emf_constant: 0.0145, voltage_max: 12.0}               # k_E [V s/rad], e [V]
ground: {friction: 1.8, gravity: 9.81}                               # mu, g [m/s^2]
# optional: motor.wheel_speed_max [rad/s]; when absent, u is the steady no-load wheel speed of (20),
#   e / (n (k_E + k_3/(k_lr k_M))) = 59.00 rad/s here
