"""The numba kernel: state layout, right-hand side and integrators.

This package imports nothing from the layers above it (parameters, environments, tools).

numba's ``cache=True`` keys a function's cache on its own file only, while the kernel reads
index constants from :mod:`layout` and inlines helpers across files. To make a change in any
kernel file recompile everything, the cache lives in a directory named after a hash of all of
this package's sources (under ``NUMBA_CACHE_DIR`` if the user set one).
"""

from __future__ import annotations

import hashlib
import os
from pathlib import Path

import numba


def _source_hash() -> str:
    h = hashlib.sha256()
    for f in sorted(Path(__file__).parent.glob("*.py")):
        h.update(f.name.encode())
        h.update(f.read_bytes())
    h.update(numba.__version__.encode())
    return h.hexdigest()[:16]


def _cache_root() -> Path:
    user = os.environ.get("NUMBA_CACHE_DIR")
    if user:
        return Path(user) / "crane_env"
    xdg = os.environ.get("XDG_CACHE_HOME") or os.path.join(os.path.expanduser("~"), ".cache")
    return Path(xdg) / "crane_env" / "numba"


KERNEL_HASH = _source_hash()
CACHE_DIR = _cache_root() / KERNEL_HASH

_previous = numba.config.CACHE_DIR
numba.config.CACHE_DIR = str(CACHE_DIR)
try:
    from crane_env.kernel import layout  # noqa: E402
    from crane_env.kernel.integrator import (  # noqa: E402
        STATUS_CARDAN,
        STATUS_LEDGER,
        STATUS_NONFINITE,
        STATUS_OK,
        advance,
        advance_ramp,
        batch_advance,
        batch_advance_parallel,
        evaluate,
        new_work,
        record,
        rk4_step,
        sheave_damping,
    )
    from crane_env.kernel.physics import rhs  # noqa: E402
finally:
    numba.config.CACHE_DIR = _previous

__all__ = ["CACHE_DIR", "KERNEL_HASH", "STATUS_CARDAN", "STATUS_LEDGER", "STATUS_NONFINITE", "STATUS_OK", "advance", "advance_ramp",
           "batch_advance", "batch_advance_parallel", "evaluate", "layout", "new_work", "record",
           "rhs", "rk4_step", "sheave_damping"]
