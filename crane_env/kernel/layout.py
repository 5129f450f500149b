"""Index layout of the kernel's flat float64 arrays: state, parameters, auxiliary outputs.

The single place that names every index. Each array is an ordered list of fields, each
``(constant, width or element names, meaning)``; the offsets are generated from the order
(:func:`_offsets`), so inserting a field renumbers the ones after it and no index is typed by
hand. The generated module constants (``S_*``, ``P_*``, ``A_*`` and the sizes ``N_*``) are
plain ints: the kernel reads them as compile-time integers, and :mod:`crane_env.kernel` keys
numba's cache on this file's content, so a change here recompiles the kernel.

Conventions: Z up, X along the container length, Y across; the container's world position is
its centre of mass; angles are Cardan angles, A = Rx(th1) Ry(th2) Rz(th3), body rates
w = G2(th) th_dot (the paper's eq. 34). Ropes: rope 0 ("left", x = -a1) and rope 1 ("right", x = +a2),
each reeved 2:1: drum -> fall A (y = -b) -> 3 spreader sheaves -> fall B (y = +b) -> trolley.
Falls are numbered 0: rope 0 A, 1: rope 0 B, 2: rope 1 A, 3: rope 1 B.
"""

from __future__ import annotations


def _offsets(fields) -> tuple[dict[str, int], int, list[str]]:
    """``({constant: offset}, total width, element names)`` of an ordered field list; a field's
    second entry is its width (int) or the names of its elements (list of str)."""
    index: dict[str, int] = {}
    names: list[str] = []
    n = 0
    for const, shape, _meaning in fields:
        if const in index:
            raise ValueError(f"duplicate layout field {const}")
        index[const] = n
        if isinstance(shape, int):
            width = shape
            names += [const] if width == 1 else [f"{const}_{i}" for i in range(width)]
        else:
            width = len(shape)
            names += list(shape)
        n += width
    return index, n, names


def _names(prefix: str, n: int) -> list[str]:
    return [f"{prefix}_{i}" for i in range(n)]


# ---------------------------------------------------------------- state vector
#: the dynamic states, in order
DYNAMIC_FIELDS = (
    ("S_WREF", ["w_ref"], "ramped motor speed reference (rad/s)"),
    ("S_M", ["motor_torque"], "motor torque (N m)"),
    ("S_PHI1", ["phi1"], "motor rotor angle (rad)"),
    ("S_W1", ["w1"], "motor rotor speed (rad/s)"),
    ("S_PHI2", ["phi2"], "gearbox output angle (rad)"),
    ("S_W2", ["w2"], "gearbox output speed (rad/s)"),
    ("S_PHI10", ["phi10"], "drum angle (rad), positive winds rope in (hoisting)"),
    ("S_W10", ["w10"], "drum speed (rad/s)"),
    ("S_DX", ["drum_x"], "drum centre X in the bearing (m)"),
    ("S_DZ", ["drum_z"], "drum centre Z in the bearing (m)"),
    ("S_DVX", ["drum_vx"], "drum centre X velocity (m/s)"),
    ("S_DVZ", ["drum_vz"], "drum centre Z velocity (m/s)"),
    ("S_SHEAVE_PHI", [f"sheave_phi_{r}{j}" for r in range(2) for j in range(3)],
     "6 sheave angles (rad): rope r, sheave j at S_SHEAVE_PHI + 3 r + j"),
    ("S_SHEAVE_W", [f"sheave_w_{r}{j}" for r in range(2) for j in range(3)],
     "6 sheave speeds (rad/s)"),
    ("S_POS", ["x", "y", "z"], "container centre of mass X, Y, Z (m)"),
    ("S_ANG", ["th1", "th2", "th3"], "Cardan angles th1, th2, th3 (rad)"),
    ("S_VEL", ["vx", "vy", "vz"], "centre-of-mass velocity (m/s)"),
    ("S_ANGD", ["th1_dot", "th2_dot", "th3_dot"], "Cardan angle rates (rad/s)"),
)
#: the energy ledger (J), integrated with the dynamic states and stored after them
LEDGER_FIELDS = (
    ("S_E_MOTOR", ["motor_work"], "work of the motor torque on the rotor"),
    ("S_E_WALL", ["wall_work"], "work of the moving hold (walls and floor) on the container"),
    ("S_D_ROPE", ["rope_damping"], "viscous dissipation in the ropes"),
    ("S_E_ROPE_PAID", ["rope_paid"],
     "strain energy carried by rope paid onto / off the drum and sheaves"),
    ("S_D_SHAFT", ["shaft_damping"],
     "viscous losses of shafts, gearbox, drum and sheave bearings"),
    ("S_D_BEARING_CONTACT", ["bearing_contact"], "hysteresis in the drum journal contact"),
    ("S_D_BEARING_FRICTION", ["bearing_friction"], "friction in the drum journal"),
    ("S_D_WALL_CONTACT", ["wall_contact"], "hysteresis of corner-wall contacts"),
    ("S_D_WALL_FRICTION", ["wall_friction"], "friction of corner-wall contacts"),
    ("S_D_FLOOR_CONTACT", ["floor_contact"],
     "hysteresis of the container on the floor (stack below)"),
    ("S_D_FLOOR_FRICTION", ["floor_friction"], "friction on the floor"),
    ("S_D_RIM", ["rim_release"],
     "contact energy released as corners pass the cell guides' entry chamfer"),
    ("S_D_BRAKE", ["brake_friction"],
     "friction in the holding brake, its presliding spring's energy at release included"),
)
#: dynamic states added after the ledger (issue 13), so the indices before stay those of
#: saved data; integrated like the others
LATE_DYNAMIC_FIELDS = (
    ("S_BRAKE_Z", ["brake_z"],
     "presliding deflection of the set holding brake at the motor shaft (rad; Dahl)"),
)

#: discrete memory of the contact laws and the brake, stored after the ledger: the right-hand
#: side reads it and gives it a zero derivative; the integrator updates it between steps
#: (:func:`crane_env.kernel.integrator.latch_memory`). It lives in the state vector so that a
#: snapshot of the state (the envs' get_state / set_state, the task kernels' rollback) carries it.
MEMORY_FIELDS = (
    ("S_BRAKE_SET", ["brake_set"], "1.0 while the holding brake is set, 0.0 released"),
    ("S_WALL_VIMP", [f"wall_vimp_{k}{ax}" for k in range(8) for ax in "xy"],
     "16 approach speeds (m/s) of corner k towards its nearer X (2 k) and Y (2 k + 1) wall: "
     "tracked while the corner is off that wall, frozen while in contact (the impact speed of "
     "the Lankarani-Nikravesh damping)"),
    ("S_EDGE_VIMP", [f"edge_vimp_{e}{ax}" for e in range(4) for ax in "xy"],
     "8 approach speeds (m/s) of vertical edge e (corners e, e + 4) towards the top edge of its "
     "nearer X (2 e) and Y (2 e + 1) wall, latched as S_WALL_VIMP"),
)

# ---------------------------------------------------------------- parameter vector
PARAM_FIELDS = (
    ("P_G", 1, "gravity (m/s^2)"),
    ("P_W0", 1, "synchronous speed (rad/s)"),
    ("P_DV", 1, "torque lag rate (1/s)"),
    ("P_BETA", 1, "slip gain (N m s/rad)"),
    ("P_I1", 1, "rotor inertia (kg m^2)"),
    ("P_MMAX", 1, "torque limit (N m)"),
    ("P_RAMP", 1, "reference ramp rate (rad/s^2)"),
    ("P_RAMP_GAIN", 1, "tracking gain of the ramp inside its rate limit (1/s)"),
    ("P_U", 1, "gear ratio (-)"),
    ("P_I2", 1, "gearbox output inertia (kg m^2)"),
    ("P_K12", 1, "motor-side shaft stiffness (N m/rad)"),
    ("P_C12", 1, "motor-side shaft damping (N m s/rad)"),
    ("P_K910", 1, "drum-side shaft stiffness (N m/rad)"),
    ("P_C910", 1, "drum-side shaft damping (N m s/rad)"),
    ("P_C2", 1, "gearbox viscous loss (N m s/rad)"),
    ("P_R10", 1, "drum radius (m)"),
    ("P_M10", 1, "drum mass (kg)"),
    ("P_I10", 1, "drum inertia (kg m^2)"),
    ("P_C10", 1, "drum viscous loss (N m s/rad)"),
    ("P_RSHAFT", 1, "drum journal radius (m)"),
    ("P_CLEAR", 1, "bearing clearance (m)"),
    ("P_KB", 1, "bearing Hertz stiffness (N/m^n)"),
    ("P_NB", 1, "bearing exponent"),
    ("P_CHIB", 1, "bearing Hunt-Crossley damping factor (s/m)"),
    ("P_MUB0", 1, "bearing static friction coefficient"),
    ("P_MUB1", 1, "bearing kinetic friction coefficient"),
    ("P_RIGID_DRUM", 1, "1.0: drum centre fixed"),
    ("P_EA", 1, "rope axial stiffness E A (N)"),
    ("P_TAU_ROPE", 1, "stiffness-proportional rope damping time (s)"),
    ("P_RS", 1, "sheave radius (m)"),
    ("P_IS", 1, "sheave inertia (kg m^2)"),
    ("P_CS", 1, "sheave viscous loss (N m s/rad)"),
    ("P_LSEG", 1, "inter-sheave segment length (m)"),
    ("P_MASSLESS", 1, "1.0: massless sheaves, one tension per rope"),
    ("P_L0", 4, "4 unstretched fall lengths at drum/sheave angle 0 (m), falls 0..3"),
    ("P_ZTOP", 1, "height of the trolley ends of the falls (m)"),
    ("P_MASS", 1, "suspended mass: cargo + spreader (kg)"),
    ("P_IXX", 1, "inertia about the centre of mass, body axes (kg m^2)"),
    ("P_IYY", 1, ""),
    ("P_IZZ", 1, ""),
    ("P_LX", 1, "container half-length (m)"),
    ("P_LY", 1, "container half-width (m)"),
    ("P_LZ", 1, "container half-height (m)"),
    ("P_COM", 3, "centre-of-mass offset in the body frame, 3 (m)"),
    ("P_AX_L", 1, "X of rope 0 falls (negative, m)"),
    ("P_AX_R", 1, "X of rope 1 falls (m)"),
    ("P_AY", 1, "Y half-spacing of falls (m)"),
    ("P_AZ", 1, "Z of the attachments above the geometric centre (m)"),
    ("P_DEPTH", 1, "hold depth (m)"),
    ("P_GAPX", 1, "gap per side X (m)"),
    ("P_GAPY", 1, "gap per side Y (m)"),
    ("P_KW", 1, "wall Hertz stiffness"),
    ("P_NW", 1, "wall exponent"),
    ("P_ZETAW", 1, "dimensionless wall damping zeta(e): chi = zeta / v_impact"),
    ("P_MUW0", 1, "wall static friction coefficient"),
    ("P_MUW1", 1, "wall kinetic friction coefficient"),
    ("P_VS", 1, "Stribeck speed (m/s)"),
    ("P_EPS", 1, "friction regularisation (m/s)"),
    ("P_KF", 1, "floor stiffness"),
    ("P_MUF", 1, "floor friction"),
    ("P_EPSF", 1, "floor regularisation (m/s)"),
    ("P_SHIP_A", 3, "ship amplitude X, Y, Z (m)"),
    ("P_SHIP_W", 3, "ship angular frequency X, Y, Z (rad/s)"),
    ("P_SHIP_PH", 3, "ship phase X, Y, Z (rad)"),
    ("P_CHAMFER", 1,
     "height of the entry chamfer below the rim over which the walls fade out (m)"),
    ("P_EQUALISED", 1,
     "1.0: both ropes joined by an equaliser (one tension; massless sheaves only)"),
    ("P_FALL_DX", 1, "X shift of the fall attachments from the pattern about the geometric "
                     "centre, body frame (m): 0, or the CoM offset (model.fall_layout)"),
    ("P_FALL_DY", 1, "Y shift of the same (m)"),
    # appended (issue 13), so the indices before stay those of saved data
    ("P_VIMP_MIN", 1, "smallest impact speed of the wall damping (m/s)"),
    ("P_CHIF", 1, "floor Hunt-Crossley damping factor (s/m)"),
    ("P_BRAKE_ON", 1, "1.0: the holding brake is fitted (brake.enabled)"),
    ("P_BRAKE_CAP", 1, "holding brake's torque capacity at the motor shaft (N m)"),
    ("P_BRAKE_K", 1, "set brake's presliding stiffness at the motor shaft (N m/rad)"),
    ("P_BRAKE_WSET", 1, "motor speed below which the brake sets at zero reference (rad/s)"),
    ("P_BRAKE_DEAD", 1, "speed command (and ramped reference) that counts as zero (rad/s)"),
)

# ---------------------------------------------------------------- auxiliary outputs
AUX_FIELDS = (
    ("A_FALL_T", _names("fall_tension", 4), "4 fall tensions (N)"),
    ("A_SEG_T", _names("segment_tension", 4),
     "4 inter-sheave segment tensions (N): rope r, segment j at A_SEG_T + 2 r + j"),
    ("A_CORNER_FN", _names("corner_normal_force", 8),
     "8 corner wall normal forces (N), X and Y walls added; a top corner's (4-7) includes "
     "its vertical edge's force on the walls' top edge (the rim)"),
    ("A_FLOOR_FN", _names("floor_force", 4), "4 floor normal forces at the bottom corners (N)"),
    ("A_WALL_FN", ["wall_force_px", "wall_force_mx", "wall_force_py", "wall_force_my"],
     "normal force per wall: +X, -X, +Y, -Y (N)"),
    ("A_MOTOR_TORQUE", ["motor_torque"], "applied motor torque (N m)"),
    ("A_MOTOR_POWER", ["motor_power"], "motor shaft power M w1 (W)"),
    ("A_WALL_FRICTION_POWER", ["wall_friction_power"],
     "dissipated by corner-wall friction (W, >= 0)"),
    ("A_FLOOR_FRICTION_POWER", ["floor_friction_power"],
     "dissipated by floor friction (W, >= 0)"),
    ("A_BEARING_FRICTION_POWER", ["bearing_friction_power"],
     "dissipated in the drum journal (W, >= 0)"),
    ("A_BEARING_FN", ["bearing_force"], "journal normal force (N)"),
    ("A_SHIP_POS", ["ship_x", "ship_y", "ship_z"], "hold offset X, Y, Z (m)"),
    ("A_SHIP_VEL", ["ship_vx", "ship_vy", "ship_vz"], "hold velocity (m/s)"),
    ("A_U_ROPE", ["u_rope"], "strain energy of all rope segments (J)"),
    ("A_U_CONTACT", ["u_contact"], "elastic energy of wall + floor + bearing contacts (J)"),
    ("A_U_SHAFT", ["u_shaft"], "elastic energy of the two shafts (J)"),
    ("A_KINETIC", ["kinetic"], "kinetic energy of every body (J)"),
    ("A_POTENTIAL", ["potential"], "gravity potential of container and drum (J)"),
    ("A_N_WALL_CONTACTS", ["n_wall_contacts"], "number of active corner-wall contacts"),
    ("A_WALL_FORCE", ["contact_force_x", "contact_force_y", "contact_force_z"],
     "total wall + floor force on the container, X, Y, Z (N)"),
    ("A_PEAK_CORNER_FN", ["peak_corner_force"],
     "largest corner wall normal force during the last advance() call (N)"),
    ("A_PEAK_FALL_T", ["peak_fall_tension"],
     "largest fall tension during the last advance() call (N)"),
    ("A_PEAK_MOTOR_POWER", ["peak_motor_power"],
     "largest motor shaft power M w1 during the last advance() call (W)"),
    ("A_PEAK_ACC_Z", ["peak_acc_z"],
     "largest |vertical acceleration| of the container's CoM, same (m/s^2)"),
    # appended (issue 13), so the indices before stay those of saved data
    ("A_WALL_APPROACH", [f"wall_approach_{k}{ax}" for k in range(8) for ax in "xy"],
     "16 approach speeds (m/s, >= 0) of corner k towards its nearer X / Y wall while off it, "
     "-1 while in contact with it (read by the integrator's latch)"),
    ("A_EDGE_APPROACH", [f"edge_approach_{e}{ax}" for e in range(4) for ax in "xy"],
     "8 approach speeds (m/s, >= 0) of vertical edge e towards its nearer X / Y wall's top "
     "edge while it straddles the rim off it, -1 in contact"),
    ("A_EDGE_PEN", [f"edge_penetration_{e}{ax}" for e in range(4) for ax in "xy"],
     "8 penetrations (m, >= 0) of vertical edge e through its nearer X / Y wall's top edge"),
)

_state_index, N_STATE, STATE_NAMES = _offsets(DYNAMIC_FIELDS + LEDGER_FIELDS
                                              + LATE_DYNAMIC_FIELDS + MEMORY_FIELDS)
N_DYN = sum(len(names) for _, names, _ in DYNAMIC_FIELDS)  # the ledger starts here
N_LEDGER = sum(len(names) for _, names, _ in LEDGER_FIELDS)
N_LATE_DYN = sum(len(names) for _, names, _ in LATE_DYNAMIC_FIELDS)
N_MEMORY_START = N_DYN + N_LEDGER + N_LATE_DYN  # the memory starts here
_param_index, N_PARAM, PARAM_NAMES = _offsets(PARAM_FIELDS)
_aux_index, N_AUX, AUX_NAMES = _offsets(AUX_FIELDS)
# the generated constants S_*, P_*, A_* as module globals (plain ints)
globals().update(_state_index)
globals().update(_param_index)
globals().update(_aux_index)
LEDGER_NAMES = STATE_NAMES[N_DYN:N_DYN + N_LEDGER]
MEMORY_NAMES = STATE_NAMES[N_MEMORY_START:]

# corner k of the container in body coordinates: (SX[k] Lx, SY[k] Ly, SZ[k] Lz); the first
# four are the bottom corners (they rest on the floor)
CORNER_SIGNS = (
    (-1.0, -1.0, -1.0), (1.0, -1.0, -1.0), (1.0, 1.0, -1.0), (-1.0, 1.0, -1.0),
    (-1.0, -1.0, 1.0), (1.0, -1.0, 1.0), (1.0, 1.0, 1.0), (-1.0, 1.0, 1.0),
)

assert len(STATE_NAMES) == N_STATE
assert len(AUX_NAMES) == N_AUX
