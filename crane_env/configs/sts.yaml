# A modern ship-to-shore crane (engineering estimate, not from the paper): telescopic twin-lift
# spreader of 10 t, 4 falls, rated-load hoist speed 90 m/min (1.5 m/s) from a 2 x 400 kW
# drive, deeper hold. Same model, other numbers; units SI.
name: sts
motor:
  synchronous_speed: 104.72   # rad/s: 6-pole, 50 Hz
  lag_rate: 400.0
  slip_gain: 4000.0           # N m s/rad
  rotor_inertia: 25.0
  torque_limit: 17000.0       # N m, ~2.2 x rated 7640 N m
  ramp_time: 1.5
gearbox:
  ratio: 30.0                 # hook speed 104.72/30 * 0.86/2 = 1.50 m/s
  output_inertia: 3000.0
  motor_shaft_stiffness: 5.0e5
  motor_shaft_damping: 500.0
  drum_shaft_stiffness: 3.0e7
  drum_shaft_damping: 2.0e4
drum:
  radius: 0.86
  mass: 8000.0
  inertia: 3000.0
  shaft_radius: 0.15
  clearance: 2.0e-4
  bearing_stiffness: 2.0e11
rope:
  metallic_area: 5.9e-4
  youngs_modulus: 1.0e11
  damping: 3.0e4
  initial_fall_length: 40.0
container:
  length: 12.192              # 40 ft box
  width: 2.438
  height: 2.896               # high cube
  spreader_mass: 10000.0
  attach_x_left: 5.0
  attach_x_right: 5.0
  attach_y: 0.9
  spreader_height: 0.5
hold:
  depth: 14.0
model:
  drum_support: bearing
  sheaves: inertial
