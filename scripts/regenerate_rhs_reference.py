"""Regenerate the right-hand-side reference checked bit for bit by tests/test_rhs_reference.py.

The reference holds states of four fidelities (full model; massless sheaves; equalised ropes;
rigid drum) along a 28 t lift (resting on the floor, taking up the ropes, hoisting with wall
contacts in the hold, free above it) with their parameter vectors, and the derivatives and
outputs of ``rhs`` there. It was written by the monolithic ``rhs_ship`` before it was split
into components (issue 13), so the test pins that the split changed no bit. Regenerate only
when the physics changes on purpose:

    .venv/bin/python scripts/regenerate_rhs_reference.py
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

import crane_env
from crane_env import Scenario, simulate
from crane_env.kernel import layout as L
from crane_env.kernel import rhs

REFERENCE = Path(__file__).resolve().parent.parent / "tests" / "golden" / "rhs_reference.npz"
VARIANTS = {
    "full": {},
    "massless": {"model": {"sheaves": "massless"}},
    "equalised": {"model": {"sheaves": "massless", "reeving": "equalised"}},
    "rigid": {"model": {"drum_support": "rigid"}},
}


def cases() -> dict[str, np.ndarray]:
    """States, times, parameters, derivatives and outputs of every variant."""
    base = crane_env.load_config("paper")
    out = {}
    for name, over in VARIANTS.items():
        tr = simulate(base.replace(**over) if over else base, Scenario(cargo_mass=28000.0),
                      1.0, t_end=18.0)
        contact = np.flatnonzero(tr.aux[:, L.A_N_WALL_CONTACTS] > 0)
        rows = sorted({0, 2, 10, 40, len(tr.t) - 1, *contact[:: max(1, len(contact) // 6)]})
        n_param = len(tr.params)  # all of them: the ones appended later (issue 13) are not 0
        dys = np.zeros((len(rows), L.N_STATE))
        auxs = np.zeros((len(rows), L.N_AUX))
        for i, r in enumerate(rows):
            rhs(float(tr.t[r]), tr.states[r].copy(), tr.params, float(tr.params[L.P_W0]),
                dys[i], auxs[i])
        out[f"{name}_t"] = tr.t[rows]
        out[f"{name}_y"] = tr.states[rows]
        out[f"{name}_p"] = tr.params[:n_param]
        out[f"{name}_dy"] = dys
        out[f"{name}_aux"] = auxs
    return out


if __name__ == "__main__":
    from crane_env.io import atomic_path

    data = cases()
    with atomic_path(REFERENCE) as tmp:
        np.savez(tmp, **data)
    print(f"wrote {REFERENCE}: {sum(len(v) for k, v in data.items() if k.endswith('_t'))} states")
