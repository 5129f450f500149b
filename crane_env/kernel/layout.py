"""Index layout of the kernel's flat float64 arrays: state, parameters, auxiliary outputs.

The single place that names every index. The kernel reads these module constants as
compile-time integers; :mod:`crane_env.kernel` keys numba's cache on this file's content, so a
change here recompiles the kernel.

Conventions: Z up, X along the container length, Y across; the container's world position is
its centre of mass; angles are Cardan angles, A = Rx(th1) Ry(th2) Rz(th3), body rates
w = G2(th) th_dot (the paper's eq. 34). Ropes: rope 0 ("left", x = -a1) and rope 1 ("right", x = +a2),
each reeved 2:1: drum -> fall A (y = -b) -> 3 spreader sheaves -> fall B (y = +b) -> trolley.
Falls are numbered 0: rope 0 A, 1: rope 0 B, 2: rope 1 A, 3: rope 1 B.
"""

# ---------------------------------------------------------------- state vector
S_WREF = 0  # ramped motor speed reference (rad/s)
S_M = 1  # motor torque (N m)
S_PHI1 = 2  # motor rotor angle (rad)
S_W1 = 3  # motor rotor speed (rad/s)
S_PHI2 = 4  # gearbox output angle (rad)
S_W2 = 5  # gearbox output speed (rad/s)
S_PHI10 = 6  # drum angle (rad), positive winds rope in (hoisting)
S_W10 = 7  # drum speed (rad/s)
S_DX = 8  # drum centre X in the bearing (m)
S_DZ = 9  # drum centre Z in the bearing (m)
S_DVX = 10  # drum centre X velocity (m/s)
S_DVZ = 11  # drum centre Z velocity (m/s)
S_SHEAVE_PHI = 12  # 6 sheave angles (rad): rope r, sheave j at 12 + 3 r + j
S_SHEAVE_W = 18  # 6 sheave speeds (rad/s)
S_POS = 24  # container centre of mass X, Y, Z (m)
S_ANG = 27  # Cardan angles th1, th2, th3 (rad)
S_VEL = 30  # centre-of-mass velocity (m/s)
S_ANGD = 33  # Cardan angle rates (rad/s)
N_DYN = 36  # number of dynamic states; the energy ledger follows (J), integrated with them
S_E_MOTOR = 36  # work of the motor torque on the rotor
S_E_WALL = 37  # work of the moving hold (walls and floor) on the container
S_D_ROPE = 38  # viscous dissipation in the ropes
S_E_ROPE_PAID = 39  # strain energy carried by rope paid onto / off the drum and sheaves
S_D_SHAFT = 40  # viscous losses of shafts, gearbox, drum and sheave bearings
S_D_BEARING_CONTACT = 41  # hysteresis in the drum journal contact
S_D_BEARING_FRICTION = 42  # friction in the drum journal
S_D_WALL_CONTACT = 43  # hysteresis of corner-wall contacts
S_D_WALL_FRICTION = 44  # friction of corner-wall contacts
S_D_FLOOR_CONTACT = 45  # hysteresis of the container on the floor (stack below)
S_D_FLOOR_FRICTION = 46  # friction on the floor
S_D_RIM = 47  # contact energy released as corners pass the cell guides' entry chamfer
N_STATE = 48

STATE_NAMES = (
    ["w_ref", "motor_torque", "phi1", "w1", "phi2", "w2", "phi10", "w10", "drum_x", "drum_z",
     "drum_vx", "drum_vz"]
    + [f"sheave_phi_{r}{j}" for r in range(2) for j in range(3)]
    + [f"sheave_w_{r}{j}" for r in range(2) for j in range(3)]
    + ["x", "y", "z", "th1", "th2", "th3", "vx", "vy", "vz", "th1_dot", "th2_dot", "th3_dot"]
    + ["motor_work", "wall_work", "rope_damping", "rope_paid", "shaft_damping",
       "bearing_contact", "bearing_friction", "wall_contact", "wall_friction", "floor_contact",
       "floor_friction", "rim_release"]
)
LEDGER_NAMES = STATE_NAMES[N_DYN:]

# ---------------------------------------------------------------- parameter vector
P_G = 0  # gravity (m/s^2)
P_W0 = 1  # synchronous speed (rad/s)
P_DV = 2  # torque lag rate (1/s)
P_BETA = 3  # slip gain (N m s/rad)
P_I1 = 4  # rotor inertia (kg m^2)
P_MMAX = 5  # torque limit (N m)
P_RAMP = 6  # reference ramp rate (rad/s^2)
P_RAMP_GAIN = 7  # tracking gain of the ramp inside its rate limit (1/s)
P_U = 8  # gear ratio (-)
P_I2 = 9  # gearbox output inertia (kg m^2)
P_K12 = 10
P_C12 = 11
P_K910 = 12
P_C910 = 13
P_C2 = 14
P_R10 = 15  # drum radius (m)
P_M10 = 16  # drum mass (kg)
P_I10 = 17  # drum inertia (kg m^2)
P_C10 = 18
P_RSHAFT = 19
P_CLEAR = 20  # bearing clearance (m)
P_KB = 21  # bearing Hertz stiffness (N/m^n)
P_NB = 22  # bearing exponent
P_CHIB = 23  # bearing Hunt-Crossley damping factor (s/m)
P_MUB0 = 24
P_MUB1 = 25
P_RIGID_DRUM = 26  # 1.0: drum centre fixed
P_EA = 27  # rope axial stiffness E A (N)
P_TAU_ROPE = 28  # stiffness-proportional rope damping time (s)
P_RS = 29  # sheave radius (m)
P_IS = 30  # sheave inertia (kg m^2)
P_CS = 31  # sheave viscous loss (N m s/rad)
P_LSEG = 32  # inter-sheave segment length (m)
P_MASSLESS = 33  # 1.0: massless sheaves, one tension per rope
P_L0 = 34  # 4 unstretched fall lengths at drum/sheave angle 0 (m), falls 0..3
P_ZTOP = 38  # height of the trolley ends of the falls (m)
P_MASS = 39  # suspended mass: cargo + spreader (kg)
P_IXX = 40  # inertia about the centre of mass, body axes (kg m^2)
P_IYY = 41
P_IZZ = 42
P_LX = 43  # container half-length (m)
P_LY = 44  # container half-width (m)
P_LZ = 45  # container half-height (m)
P_COM = 46  # centre-of-mass offset in the body frame, 3 (m)
P_AX_L = 49  # X of rope 0 falls (negative, m)
P_AX_R = 50  # X of rope 1 falls (m)
P_AY = 51  # Y half-spacing of falls (m)
P_AZ = 52  # Z of the attachments above the geometric centre (m)
P_DEPTH = 53  # hold depth (m)
P_GAPX = 54  # gap per side X (m)
P_GAPY = 55
P_KW = 56  # wall Hertz stiffness
P_NW = 57  # wall exponent
P_CHIW = 58  # wall damping factor (s/m)
P_MUW0 = 59
P_MUW1 = 60
P_VS = 61  # Stribeck speed (m/s)
P_EPS = 62  # friction regularisation (m/s)
P_KF = 63  # floor stiffness
P_MUF = 64  # floor friction
P_EPSF = 65  # floor regularisation (m/s)
P_SHIP_A = 66  # ship amplitude X, Y, Z (m)
P_SHIP_W = 69  # ship angular frequency X, Y, Z (rad/s)
P_SHIP_PH = 72  # ship phase X, Y, Z (rad)
P_CHAMFER = 75  # height of the entry chamfer below the rim over which the walls fade out (m)
P_EQUALISED = 76  # 1.0: both ropes joined by an equaliser (one tension; massless sheaves only)
N_PARAM = 77

# ---------------------------------------------------------------- auxiliary outputs
A_FALL_T = 0  # 4 fall tensions (N)
A_SEG_T = 4  # 4 inter-sheave segment tensions (N): rope r, segment j at 4 + 2 r + j
A_CORNER_FN = 8  # 8 corner wall normal forces (N), X and Y walls added
A_FLOOR_FN = 16  # 4 floor normal forces at the bottom corners (N)
A_WALL_FN = 20  # normal force per wall: +X, -X, +Y, -Y (N)
A_MOTOR_TORQUE = 24  # applied motor torque (N m)
A_MOTOR_POWER = 25  # motor shaft power M w1 (W)
A_WALL_FRICTION_POWER = 26  # dissipated by corner-wall friction (W, >= 0)
A_FLOOR_FRICTION_POWER = 27  # dissipated by floor friction (W, >= 0)
A_BEARING_FRICTION_POWER = 28  # dissipated in the drum journal (W, >= 0)
A_BEARING_FN = 29  # journal normal force (N)
A_SHIP_POS = 30  # hold offset X, Y, Z (m)
A_SHIP_VEL = 33  # hold velocity (m/s)
A_U_ROPE = 36  # strain energy of all rope segments (J)
A_U_CONTACT = 37  # elastic energy of wall + floor + bearing contacts (J)
A_U_SHAFT = 38  # elastic energy of the two shafts (J)
A_KINETIC = 39  # kinetic energy of every body (J)
A_POTENTIAL = 40  # gravity potential of container and drum (J)
A_N_WALL_CONTACTS = 41  # number of active corner-wall contacts
A_WALL_FORCE = 42  # total wall + floor force on the container, X, Y, Z (N)
A_PEAK_CORNER_FN = 45  # largest corner wall normal force during the last advance() call (N)
A_PEAK_FALL_T = 46  # largest fall tension during the last advance() call (N)
A_PEAK_MOTOR_POWER = 47  # largest motor shaft power M w1 during the last advance() call (W)
A_PEAK_ACC_Z = 48  # largest |vertical acceleration| of the container's CoM, same (m/s^2)
N_AUX = 49

AUX_NAMES = (
    [f"fall_tension_{i}" for i in range(4)] + [f"segment_tension_{i}" for i in range(4)]
    + [f"corner_normal_force_{i}" for i in range(8)] + [f"floor_force_{i}" for i in range(4)]
    + ["wall_force_px", "wall_force_mx", "wall_force_py", "wall_force_my", "motor_torque",
       "motor_power", "wall_friction_power", "floor_friction_power", "bearing_friction_power",
       "bearing_force", "ship_x", "ship_y", "ship_z", "ship_vx", "ship_vy", "ship_vz",
       "u_rope", "u_contact", "u_shaft", "kinetic", "potential", "n_wall_contacts",
       "contact_force_x", "contact_force_y", "contact_force_z", "peak_corner_force",
       "peak_fall_tension", "peak_motor_power", "peak_acc_z"]
)

# corner k of the container in body coordinates: (SX[k] Lx, SY[k] Ly, SZ[k] Lz); the first
# four are the bottom corners (they rest on the floor)
CORNER_SIGNS = (
    (-1.0, -1.0, -1.0), (1.0, -1.0, -1.0), (1.0, 1.0, -1.0), (-1.0, 1.0, -1.0),
    (-1.0, -1.0, 1.0), (1.0, -1.0, 1.0), (1.0, 1.0, 1.0), (-1.0, 1.0, 1.0),
)

assert len(STATE_NAMES) == N_STATE
assert len(AUX_NAMES) == N_AUX
