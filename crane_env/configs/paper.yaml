# The reference crane of the paper (Bogdevicius et al. 2022), with the errata and the
# parameter derivation of docs/design.md, "Errata" and "Parameters". Units: SI (see
# crane_env/params.py for each field's unit, meaning, source and allowed range). Omitted fields
# take the paper defaults.
name: paper
motor:
  synchronous_speed: 78.83    # rad/s, 8-pole 50 Hz (the paper's Table 2)
  lag_rate: 405.3             # 1/s, d_v (the paper's Table 2)
  slip_gain: 2440.0           # N m s/rad: 1.47 % slip at the 32.3 t holding torque 2829 N m
  rotor_inertia: 10.0         # kg m^2
  torque_limit: 7930.0        # N m, 2.5 x rated torque
  ramp_time: 0.7              # s, 0 -> w0
gearbox:
  ratio: 28.0                 # 5.6 x 5
  output_inertia: 1000.0      # kg m^2, drum side
  motor_shaft_stiffness: 1.636e5   # N m/rad (the paper's Table 2)
  motor_shaft_damping: 200.0
  drum_shaft_stiffness: 1.0e7
  drum_shaft_damping: 8.0e3
drum:
  radius: 0.50                # m: hook speed 0.6935 m/s at 1.47 % slip (2:1 reeving)
  mass: 3000.0
  inertia: 600.0
  shaft_radius: 0.10
  clearance: 1.5e-4           # m radial
  bearing_stiffness: 1.0e11   # N/m^1.5
  friction_static: 0.006
  friction_kinetic: 0.004
rope:
  metallic_area: 4.10e-4      # m^2 -> EA = 4.1e7 N
  youngs_modulus: 1.0e11
  damping: 2.0e4              # N s/m per fall (the paper's Table 2)
  initial_fall_length: 30.0
sheaves:
  radius: 0.40
  inertia: 13.5
  segment_length: 0.719
container:
  length: 6.058
  width: 2.438
  height: 2.60
  spreader_mass: 300.0        # the paper's "grapper"
  attach_x_left: 1.0          # a1
  attach_x_right: 1.0         # a2
  attach_y: 0.719             # b
  spreader_height: 0.30       # h2
hold:
  depth: 10.0
  wall_stiffness: 1.5e9       # N/m^1.5 (the paper's Table 2)
  wall_exponent: 1.5
  wall_restitution: 0.5
  wall_friction_static: 0.30
  wall_friction_kinetic: 0.20
model:
  drum_support: bearing
  sheaves: inertial
  reeving: independent        # left and right ropes carry their own tension (the paper's Fig. 4)
  fall_layout: geometric_centre  # the falls about the geometric centre: "If the center of mass ... does not coincide with its geometric center ..., the tension forces on the left and right of the ropes are different" (the paper, sec. 3.1)
numerics:
  dt: 0.0                     # 0: the default step, 1e-3 s for every fidelity
  control_period: 0.0         # 0: 0.05 s for simulate's controllers, 0.1 s (or their control_period argument) for the environments
