"""A lift-off gate on a distilled student: how much of its correction to fly, chosen per lift.

A :class:`~agents.distill.DistilledPolicy` with a lift-off memory flies
``base(obs) + c(x)`` (the base profile plus its network's correction). The students save
friction and contact energy on the lifts that cost the most and lose a little on the cheap
ones, where the fixed profile is hard to beat. :class:`GatedStudent` flies the student
unchanged until its lift-off reading arrives (the load estimator's first reading, the moment
the student's memory learns the mass and the centre-of-mass offset) and from then on
``base(obs) + s c(x)``, with the scale ``s`` chosen at that moment from a fixed list
(``scales``, e.g. 0: the base profile from lift-off on, 1: the student) and kept for the rest
of the lift.

The gate is a set of regressions (:func:`agents.distill.fit` networks), one per scale but the
reference scale 1, each predicting from the student's inputs at that moment (the observation
and the reading) how much more F+C (kJ) the lift costs flown with that scale than with the
student: the gate picks the scale of the lowest prediction, and the student (scale 1) unless
some scale is predicted to save more than ``margin`` kJ. ``scripts/gate_student.py`` flies the
scales on training lifts, fits the regressions and saves the gated student.

Saved as a directory: the student's ``distilled.pt`` and ``base.json`` and ``gate.pt`` (the
regressions, the scales, the margin, or the one fixed scale, and the student's digest; another
student is refused).
"""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np

from agents.distill import (
    DistilledPolicy,
    LiftoffMemory,
    load_beside_student,
    predict,
    save_beside_student,
)
from baselines.base import HoistPolicy

GATE_FILE = "gate.pt"


def check_scales(scales: Sequence[float]) -> tuple[float, ...]:
    """The scales as a tuple; ValueError unless they are distinct finite numbers in [0, 2]
    that include 1 (the student itself, the reference of the regressions)."""
    try:
        out = tuple(float(s) for s in scales)
    except (TypeError, ValueError):
        raise ValueError(f"gate scales must be numbers, got {scales!r}") from None
    if (len(out) < 2 or not all(np.isfinite(out)) or min(out) < 0.0 or max(out) > 2.0
            or len(set(out)) != len(out) or 1.0 not in out):
        raise ValueError(f"gate scales must be at least two distinct numbers in [0, 2], one of "
                         f"them 1 (the student), got {list(out)}")
    return out


class GatedStudent(HoistPolicy):
    """``student`` until its lift-off reading, then ``base + s x correction`` with ``s`` chosen
    at that moment (see the module docstring).

    Parameters
    ----------
    student
        A :class:`~agents.distill.DistilledPolicy` whose memory is the lift-off reading
        (:class:`~agents.distill.LiftoffMemory`, whose first element says whether there is a
        reading).
    gate
        ``{"scales": [...], "models": {str(scale): fit result}, "margin": kJ}``; None with
        ``fixed``.
    fixed
        Fly this scale on every lift instead of choosing (how the training flights are made).
    record
        Keep the inputs at each lift's decision in :attr:`decisions` (episode index -> inputs;
        the episode index counts the rows of the batches since construction, in the order of
        :meth:`reset` calls: what :func:`baselines.evaluate.evaluate` run in one process
        gives).
    """

    def __init__(self, student: DistilledPolicy, gate: dict[str, Any] | None = None, *,
                 fixed: float | None = None, record: bool = False, name: str | None = None):
        if not isinstance(student.memory, LiftoffMemory):
            raise ValueError(f"GatedStudent needs a student with the lift-off reading as memory "
                             f"(dagger_planner.py fit --memory liftoff); {student.name!r} has "
                             f"{type(student.memory).__name__ if student.memory else 'none'}")
        if (gate is None) == (fixed is None):
            raise ValueError("GatedStudent: give either a gate or a fixed scale, not both or "
                             "neither")
        if fixed is not None:
            fixed = float(fixed)
            if not (np.isfinite(fixed) and 0.0 <= fixed <= 2.0):
                raise ValueError(f"GatedStudent: fixed scale must be in [0, 2], got {fixed}")
            self.scales: tuple[float, ...] = (fixed,)
        else:
            self.scales = check_scales(gate["scales"])
            missing = [s for s in self.scales if s != 1.0 and str(s) not in gate["models"]]
            if missing:
                raise ValueError(f"GatedStudent: the gate has no regression for scale(s) "
                                 f"{missing}")
            if not np.isfinite(float(gate.get("margin", 0.0))):
                raise ValueError(f"GatedStudent: margin must be finite, got {gate['margin']!r}")
        self.student, self.gate, self.fixed = student, gate, fixed
        self.name = name or (f"{student.name}_x{fixed:g}" if fixed is not None
                             else f"{student.name}_gated")
        self.record = bool(record)
        self.decisions: dict[int, np.ndarray] = {}
        self._offset, self._n = 0, 0
        self._scale: np.ndarray | None = None

    # --- HoistPolicy -------------------------------------------------------------------
    def set_observation_spec(self, spec) -> None:
        self.student.set_observation_spec(spec)

    def reset(self, num_envs: int) -> None:
        self.student.reset(num_envs)
        self._offset += self._n
        self._n = int(num_envs)
        self._scale = np.full(num_envs, np.nan)

    def choose(self, x: np.ndarray) -> np.ndarray:
        """The scale for each row of decision inputs ``x`` ``(n, n_in)``."""
        if self.fixed is not None:
            return np.full(len(x), self.fixed)
        ref = self.scales.index(1.0)
        pred = np.zeros((len(x), len(self.scales)))
        for j, s in enumerate(self.scales):
            if s != 1.0:
                pred[:, j] = predict(self.gate["models"][str(s)], x)
        best = np.argmin(pred, axis=1)
        take = pred[np.arange(len(x)), best] < -float(self.gate.get("margin", 0.0))
        return np.asarray(self.scales)[np.where(take, best, ref)]

    def act(self, obs: np.ndarray) -> np.ndarray:
        n_obs = np.shape(obs)[1]
        if self._scale is None or len(self._scale) != len(obs):
            self._scale = np.full(len(obs), np.nan)
        b, x = self.student.parts(obs)
        read = x[:, n_obs] > 0.5  # (the reading's first element: whether there is one)
        self._scale[~read] = np.nan  # (a new lift: no reading yet)
        new = read & np.isnan(self._scale)
        if new.any():
            self._scale[new] = self.choose(x[new])
            if self.record:
                for i in np.flatnonzero(new):
                    self.decisions.setdefault(self._offset + int(i), x[i].copy())
        scale = np.where(np.isnan(self._scale), 1.0, self._scale)
        return np.clip(b + scale * self.student.correction(x),
                       -1.0, 1.0).astype(np.float32)[:, None]

    # --- files -----------------------------------------------------------------------
    def save(self, directory: str | Path) -> Path:
        """The student's files and ``gate.pt`` in ``directory``
        (:func:`~agents.distill.save_beside_student`)."""
        return save_beside_student(self.student, directory, GATE_FILE,
                                   self.gate if self.gate is not None else {"fixed": self.fixed})

    @classmethod
    def load(cls, directory: str | Path, name: str | None = None) -> GatedStudent:
        name = name or Path(directory).name
        gate, student = load_beside_student(directory, GATE_FILE, name)
        if "fixed" in gate:
            return cls(student, fixed=gate["fixed"], name=name)
        return cls(student, gate, name=name)

    @staticmethod
    def looks_like(path: str | Path) -> bool:
        """Whether ``path`` is a directory saved by :meth:`save`."""
        return DistilledPolicy.looks_like(path) and (Path(path) / GATE_FILE).is_file()


__all__ = ["GATE_FILE", "GatedStudent", "check_scales"]
