"""The right-hand side reproduces, bit for bit, the reference written by the monolithic
``rhs_ship`` before its split into components (scripts/regenerate_rhs_reference.py)."""

import numpy as np
import pytest

from crane_env.kernel import layout as L
from crane_env.kernel import rhs

ROOT = __import__("pathlib").Path(__file__).resolve().parent
REF = np.load(ROOT / "golden" / "rhs_reference.npz")


@pytest.mark.parametrize("variant", ["full", "massless", "equalised", "rigid"])
def test_rhs_is_bit_identical_to_the_reference(variant):
    p = np.zeros(L.N_PARAM)
    p[:len(REF[f"{variant}_p"])] = REF[f"{variant}_p"]  # later parameters: 0 = the default
    ys, ts = REF[f"{variant}_y"], REF[f"{variant}_t"]
    assert len(ts) >= 6
    contacts = 0
    for i in range(len(ts)):
        dy = np.zeros(L.N_STATE)
        aux = np.zeros(L.N_AUX)
        rhs(float(ts[i]), ys[i].copy(), p, float(p[L.P_W0]), dy, aux)
        assert np.array_equal(dy, REF[f"{variant}_dy"][i]), (variant, i)
        assert np.array_equal(aux, REF[f"{variant}_aux"][i]), (variant, i)
        contacts += aux[L.A_N_WALL_CONTACTS] > 0
    assert contacts > 0  # the reference exercises the wall contacts
