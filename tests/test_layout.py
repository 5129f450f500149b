"""The kernel layout is generated from ordered field lists (kernel/layout.py)."""

import pytest

from crane_env.kernel import layout as L


@pytest.mark.parametrize("fields, total", [
    (L.DYNAMIC_FIELDS + L.LEDGER_FIELDS + L.LATE_DYNAMIC_FIELDS + L.MEMORY_FIELDS, L.N_STATE),
    (L.PARAM_FIELDS, L.N_PARAM),
    (L.AUX_FIELDS, L.N_AUX)])
def test_offsets_follow_the_field_order(fields, total):
    n = 0
    for const, shape, _ in fields:
        value = getattr(L, const)
        assert type(value) is int and value == n, const  # numba reads a plain int
        n += shape if isinstance(shape, int) else len(shape)
    assert n == total


def test_values_are_those_the_saved_data_use():
    """Recordings, golden files and checkpoints index these arrays: the generated values are
    the hand-numbered ones they were written with."""
    assert (L.S_WREF, L.S_SHEAVE_PHI, L.S_SHEAVE_W, L.S_POS, L.S_ANG, L.S_VEL, L.S_ANGD) == (
        0, 12, 18, 24, 27, 30, 33)
    assert (L.N_DYN, L.S_E_MOTOR, L.S_D_RIM) == (36, 36, 47)
    # issue 13 appended the brake's ledger term, its state and the contact memory
    assert (L.S_D_BRAKE, L.S_BRAKE_Z, L.S_BRAKE_SET, L.S_WALL_VIMP, L.N_STATE) == (
        48, 49, 50, 51, 75)
    assert (L.P_L0, L.P_ZTOP, L.P_COM, L.P_AX_L, L.P_SHIP_A, L.P_SHIP_W, L.P_SHIP_PH,
            L.P_CHAMFER, L.P_EQUALISED) == (34, 38, 46, 49, 66, 69, 72, 75, 76)
    assert (L.A_SEG_T, L.A_CORNER_FN, L.A_FLOOR_FN, L.A_WALL_FN, L.A_MOTOR_TORQUE,
            L.A_SHIP_POS, L.A_WALL_FORCE, L.A_PEAK_ACC_Z, L.N_AUX) == (
        4, 8, 16, 20, 24, 30, 42, 48, 81)
    assert L.STATE_NAMES[L.S_POS:L.S_POS + 3] == ["x", "y", "z"]
    assert L.AUX_NAMES[L.A_MOTOR_POWER] == "motor_power"
    assert L.LEDGER_NAMES[0] == "motor_work" and len(L.LEDGER_NAMES) == L.N_LEDGER == 13
    assert L.LEDGER_NAMES[-1] == "brake_friction"
    assert L.MEMORY_NAMES[0] == "brake_set" and L.N_STATE - L.N_MEMORY_START == 25


def test_a_duplicate_field_is_refused():
    with pytest.raises(ValueError, match="duplicate"):
        L._offsets((("X_A", 1, ""), ("X_A", 2, "")))
