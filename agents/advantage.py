"""A value-based student: the planner's whole candidate set learnt as an advantage, flown by
acting greedily on it.

The policy-improvement teacher (:class:`baselines.planner.Planner` with ``continue_with``)
scores, at every plan, ``iterations x candidates`` changes to a student's correction over
the next ``window`` s (``knots`` levels each, linear between them), each followed by the
student: their model returns less that of no change are the **advantages** of those changes
over the student, in the teacher's model. A residual student (:mod:`agents.distill`) learns
only the best of them (or the last elite's mean); :class:`AdvantageStudent` learns all of
them, as a function of the student's inputs ``x`` (the observation and its lift-off reading)
and the change's levels ``l``, in the form

    A(x, l) = g(x) . l - 1/2 l' H(x) l,    H(x) = M(x) M(x)' (positive definite),

one network giving ``g`` and the lower triangle ``M``, fitted by least squares to each
plan's advantages in units of their spread over its candidates (:func:`per_plan`). Its
maximiser ``l* = H^-1 g`` (clipped to the teacher's range of changes) is the best change the
fit knows, and the student flies ``clip(base + c(x) + s l*_0(x))`` at every control step: a
share ``s`` of the change's first level, as if the teacher re-planned at every step (one step
of policy iteration on the student, greedy on a fitted advantage instead of on the teacher's
rollouts). The quadratic makes the maximiser a smooth function of the state, fitted on 48
candidates per state instead of on one label. A fit on a teacher improving on an advantage
student is added to it as its next **stage**; the stages' changes add up. A stage may be an
:func:`advantage_ensemble` of fits (of several seeds, say): it flies the maximiser of their
mean advantage.

Saved as a directory: the student's ``distilled.pt`` and ``base.json`` and ``advantage.pt``
(each stage's network state, input statistics, settings and share, and the student's digest;
another student is refused). ``scripts/advantage_student.py`` fits one on the rounds of
``scripts/dagger_planner.py collect`` (records from before the planner kept its candidates
are refused by name).
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np

from agents.distill import (
    ACTIVATIONS,
    DistilledPolicy,
    LiftoffMemory,
    check_fit_settings,
    load_beside_student,
    minibatch_steps,
    save_beside_student,
)
from baselines.base import HoistPolicy

ADVANTAGE_FILE = "advantage.pt"
#: the keys a lift record needs for an advantage fit (kept by the planner since they exist)
PLAN_KEYS = ("plan_at", "plan_levels", "plan_returns")


def plan_samples(recs: Sequence[dict], xs: Sequence[np.ndarray]
                 ) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """``(x (P, n_in), levels (P, C, K), advantage (P, C), lift (P,))`` over the plans of
    the records (``xs``: each record's inputs on its observations): each plan's inputs on the
    observation it was made on, its candidates' levels and their returns less that of its
    first candidate (no change), and the index of the record it came from. Plans made where
    the model's lift had ended (no candidates) are left out."""
    out_x, out_l, out_a, out_k = [], [], [], []
    for k, (r, x) in enumerate(zip(recs, xs, strict=True)):
        missing = [key for key in PLAN_KEYS if key not in r]
        if missing:
            raise ValueError(f"lift record {r.get('path', k)} has no {', '.join(missing)}: it "
                             f"was collected before the planner kept its candidates; collect "
                             f"the round again")
        at, lev, ret = (np.asarray(r[key]) for key in PLAN_KEYS)
        ok = np.all(np.isfinite(ret), axis=1)
        out_x.append(np.asarray(x)[at[ok]])
        out_l.append(lev[ok])
        out_a.append(ret[ok] - ret[ok][:, :1])
        out_k.append(np.full(int(ok.sum()), k))
    return (np.concatenate(out_x), np.concatenate(out_l), np.concatenate(out_a),
            np.concatenate(out_k))


#: the allowed ranges of the fit's two regularisers: :func:`fit_advantage`'s ``input_noise``
#: (standard deviations of the inputs) and :func:`per_plan`'s ``power``
INPUT_NOISE_RANGE = (0.0, 10.0)
SPREAD_POWER_RANGE = (0.0, 1.0)
INPUT_NOISE_UNIT = " (standard deviations of the inputs)"


def check_range(name: str, value: Any, bounds: tuple[float, float], unit: str = "") -> None:
    """ValueError naming ``name`` when ``value`` is not a number within ``bounds``."""
    lo, hi = bounds
    if not (isinstance(value, (int, float)) and lo <= value <= hi):
        raise ValueError(f"{name} must lie in [{lo:g}, {hi:g}]{unit}, got {value!r}")


def per_plan(adv: np.ndarray, power: float = 1.0) -> tuple[np.ndarray, np.ndarray]:
    """Each plan's advantages ``(P, C)`` divided by their spread over its candidates (to the
    ``power``: 1 puts every plan in units of its own spread, 0 leaves the raw values), and
    which plans have a spread (the others, whose candidates all did the same, say nothing
    about which is better). A plan's advantages span orders of magnitude from one state to
    the next (a contact that some candidates make and others avoid); the maximiser does not
    depend on their scale, and fitted on the raw values the few plans of largest spread decide
    the fit."""
    check_range("per_plan: power", power, SPREAD_POWER_RANGE)
    sd = adv.std(axis=1)
    ok = sd > 1e-12
    out = np.zeros_like(adv)
    out[ok] = adv[ok] / sd[ok, None] ** power
    return out, ok


def _net(n_in: int, knots: int, hidden: int, layers: int, activation: str):
    import torch.nn as nn

    act = nn.Tanh if activation == "tanh" else nn.SiLU
    mods: list = []
    width = n_in
    for _ in range(layers):
        mods += [nn.Linear(width, hidden), act()]
        width = hidden
    mods.append(nn.Linear(width, knots + knots * (knots + 1) // 2))
    return nn.Sequential(*mods)


def _quadratic(out, knots: int):
    """``(g (n, K), M (n, K, K))`` from the network's outputs: ``H = M M'``, ``M`` lower
    triangular with a positive diagonal (at least 1e-3)."""
    import torch

    g = out[:, :knots]
    rest = out[:, knots:]
    n = out.shape[0]
    m = torch.zeros(n, knots, knots, dtype=out.dtype)
    rows, cols = torch.tril_indices(knots, knots)
    m[:, rows, cols] = rest
    diag = torch.arange(knots)
    m[:, diag, diag] = torch.nn.functional.softplus(m[:, diag, diag]) + 1e-3
    return g, m


def _predict(out, levels, knots: int):
    """The advantages ``(n, C)`` of candidate levels ``(n, C, K)``."""
    import torch

    g, m = _quadratic(out, knots)
    lin = torch.einsum("nk,nck->nc", g, levels)
    proj = torch.einsum("nck,nkj->ncj", levels, m)  # (l' M: l' H l = |l' M|^2)
    return lin - 0.5 * (proj ** 2).sum(dim=2)


def fit_advantage(x: np.ndarray, levels: np.ndarray, adv: np.ndarray, *, limit: float = 0.3,
                  hidden: int = 256, layers: int = 3, activation: str = "silu",
                  epochs: int = 100, batch_size: int = 256, lr: float = 1e-3,
                  weight_decay: float = 0.0, input_noise: float = 0.0,
                  seed: int = 0) -> dict[str, Any]:
    """Fit :math:`A(x, l)` (module docstring) to the candidates' advantages by least squares
    (every candidate of a plan an equal sample; AdamW, seeded minibatches of ``batch_size``
    plans, the rate falling from ``lr`` to 0 on a cosine). ``limit``: the teacher's range of
    changes (``Planner.delta_max``), the box the maximiser is clipped to. ``input_noise``:
    the standard deviation of a seeded Gaussian noise added to the standardised inputs of
    every minibatch (0: none), a regulariser against fitting each lift's own features. Returns
    the model (state, input statistics, advantage scale, settings, final loss and the
    advantages' variance)."""
    import torch

    check_fit_settings(hidden=hidden, epochs=epochs, layers=layers, activation=activation,
                       batch_size=batch_size, lr=lr)
    x = np.asarray(x, dtype=np.float64)
    levels = np.asarray(levels, dtype=np.float64)
    adv = np.asarray(adv, dtype=np.float64)
    if not (levels.ndim == 3 and adv.shape == levels.shape[:2] and len(x) == len(adv)):
        raise ValueError(f"fit_advantage: x (P, n_in), levels (P, C, K) and advantages (P, C) "
                         f"must agree, got {x.shape}, {levels.shape}, {adv.shape}")
    if not (np.all(np.isfinite(x)) and np.all(np.isfinite(levels))
            and np.all(np.isfinite(adv))):
        raise ValueError("fit_advantage: the samples hold NaN or infinite values")
    if not (isinstance(limit, (int, float)) and 0.0 < limit <= 1.0):
        raise ValueError(f"fit_advantage: limit must lie in (0, 1], got {limit!r}")
    check_range("fit_advantage: input_noise", input_noise, INPUT_NOISE_RANGE, INPUT_NOISE_UNIT)
    knots = levels.shape[2]
    torch.manual_seed(seed)
    mean, std = x.mean(axis=0), x.std(axis=0) + 1e-6
    scale = float(adv.std()) or 1.0
    xt = torch.as_tensor((x - mean) / std, dtype=torch.float32)
    lt = torch.as_tensor(levels / limit, dtype=torch.float32)  # (levels in units of the box)
    at = torch.as_tensor(adv / scale, dtype=torch.float32)
    net = _net(x.shape[1], knots, hidden, layers, activation)
    opt = torch.optim.AdamW(net.parameters(), lr=lr, weight_decay=weight_decay)
    noise = torch.Generator().manual_seed(seed + 1)

    def loss_of(idx):
        xi = xt[idx]
        if input_noise:
            xi = xi + input_noise * torch.randn(xi.shape, generator=noise)
        return torch.mean((_predict(net(xi), lt[idx], knots) - at[idx]) ** 2)

    minibatch_steps(opt, len(x), epochs, batch_size, seed, loss_of)
    with torch.no_grad():
        loss = float(torch.mean((_predict(net(xt), lt, knots) - at) ** 2)) * scale ** 2
    return {"state": {k: v.detach().clone() for k, v in net.state_dict().items()},
            "mean": mean, "std": std, "scale": scale, "limit": float(limit), "knots": knots,
            "hidden": hidden, "layers": int(layers), "activation": activation,
            "n_in": int(x.shape[1]), "loss": loss, "samples": int(adv.size),
            "target_var": float(adv.var())}


def advantage_ensemble(models: Sequence[dict[str, Any]]) -> dict[str, Any]:
    """One advantage model whose advantage is the mean of ``models``' (each a
    :func:`fit_advantage` result, ensembles flattened into their members; fits of other seeds
    on the same plans, say): its maximiser is that of the mean quadratic,
    ``(mean_k s_k H_k)^-1 (mean_k s_k g_k)`` with ``s_k`` each member's advantage scale, not
    the mean of the members' maximisers. The members must take the same inputs, levels and
    range of changes (``n_in``, ``knots``, ``limit``); the first model's ``training`` is
    kept, every model's under ``members_training``."""
    flat: list[dict[str, Any]] = []
    for m in models:
        flat += list(m["members"]) if "members" in m else [m]
    if len(flat) < 2:
        raise ValueError(f"advantage_ensemble: needs at least two member models, got "
                         f"{len(flat)}")
    keys = {(int(m["n_in"]), int(m["knots"]), float(m["limit"])) for m in flat}
    if len(keys) != 1:
        raise ValueError(f"advantage_ensemble: the members must take the same inputs, levels "
                         f"and range of changes; got (n_in, knots, limit) {sorted(keys)}")
    n_in, knots, limit = keys.pop()
    out: dict[str, Any] = {
        "members": [{k: v for k, v in m.items() if k not in ("training", "members_training")}
                    for m in flat],
        "n_in": n_in, "knots": knots, "limit": limit,
        "samples": int(flat[0]["samples"]), "target_var": float(flat[0]["target_var"])}
    if "training" in models[0]:
        out["training"] = models[0]["training"]
    out["members_training"] = [m.get("training") for m in models]
    return out


class _Fitted:
    """A fitted advantage model (or an :func:`advantage_ensemble`'s members), evaluated with
    numpy in and out."""

    def __init__(self, model: dict[str, Any]):
        self.model = model
        self.members = list(model["members"]) if "members" in model else [model]
        for m in self.members:
            if m.get("activation") not in ACTIVATIONS:
                raise ValueError(f"advantage model: unknown activation "
                                 f"{m.get('activation')!r}")
        self.knots = int(model["knots"])
        self.nets = []
        for m in self.members:
            net = _net(int(m["n_in"]), self.knots, int(m["hidden"]), int(m["layers"]),
                       m["activation"])
            net.load_state_dict(m["state"])
            net.eval()
            self.nets.append(net)

    def _outs(self, x: np.ndarray):
        import torch

        x = np.asarray(x, dtype=np.float64)
        return [net(torch.as_tensor((x - m["mean"]) / m["std"], dtype=torch.float32))
                for net, m in zip(self.nets, self.members, strict=True)]

    def advantages(self, x: np.ndarray, levels: np.ndarray) -> np.ndarray:
        """The fitted advantages ``(n, C)`` of candidate levels ``(n, C, K)`` at inputs ``x``
        (the members' mean)."""
        import torch

        with torch.no_grad():
            lt = torch.as_tensor(np.asarray(levels) / self.model["limit"], dtype=torch.float32)
            a = [_predict(out, lt, self.knots).numpy().astype(np.float64) * m["scale"]
                 for out, m in zip(self._outs(x), self.members, strict=True)]
        return a[0] if len(a) == 1 else np.mean(a, axis=0)

    def best(self, x: np.ndarray) -> np.ndarray:
        """The maximiser ``(n, K)`` of the fitted advantage at inputs ``x`` (of the members'
        mean), clipped to the teacher's range."""
        import torch

        with torch.no_grad():
            outs = self._outs(x)
            if len(outs) == 1:
                # (H l = g by two triangular solves in double precision: M y = g, M' l = y)
                g, m = _quadratic(outs[0], self.knots)
                g, m = g.double().unsqueeze(-1), m.double()
            else:  # (the mean quadratic: g and H = M M' of each member in its own scale)
                g = 0.0
                h = 0.0
                for out, mod in zip(outs, self.members, strict=True):
                    gk, mk = _quadratic(out, self.knots)
                    mk = mk.double()
                    g = g + mod["scale"] * gk.double()
                    h = h + mod["scale"] * (mk @ mk.transpose(1, 2))
                g, m = g.unsqueeze(-1) / len(outs), torch.linalg.cholesky(h / len(outs))
            y = torch.linalg.solve_triangular(m, g, upper=False)
            lev = torch.linalg.solve_triangular(m.transpose(1, 2), y, upper=True).squeeze(-1)
        return np.clip(lev.numpy().astype(np.float64), -1.0, 1.0) * self.model["limit"]


def held_back_scores(model: dict[str, Any], x: np.ndarray, levels: np.ndarray,
                     adv: np.ndarray) -> dict[str, float]:
    """How well a fit does on plans it was not fitted on: the share of the advantages'
    variance it explains, and the share of the teacher's stake (the best candidate's
    advantage, summed over the plans) that choosing the candidate of highest fitted advantage
    would keep (NaN where no candidate beats no change)."""
    fitted = _Fitted(model)
    pred = fitted.advantages(x, levels)
    explained = 1.0 - float(np.mean((pred - adv) ** 2)) / float(adv.var())
    pick = np.argmax(pred, axis=1)
    stake = float(adv.max(axis=1).sum())
    kept = (float(adv[np.arange(len(adv)), pick].sum()) / stake if stake > 0 else math.nan)
    return {"explained": explained, "stake_kept": kept}


class AdvantageStudent(HoistPolicy):
    """``clip(base(obs) + c(x) + sum_i scale_i * l*_i,0(x), -1, 1)``: a distilled student and
    the first level of the maximiser of each of its fitted advantages (see the module
    docstring), in order: stage ``i`` was fitted on a teacher improving on the student with
    the stages before it (one step of policy iteration each).

    ``student`` is the :class:`~agents.distill.DistilledPolicy` (whose inputs every stage
    reads); ``stages`` a list of ``{"model": fit_advantage result, "scale": share of its
    change flown}``. :meth:`with_stage` adds one; :meth:`correction` (the student's and
    the stages' changes) lets a planner fly its rollouts (``Planner(continue_with=...)``)."""

    def __init__(self, student: DistilledPolicy, stages: Sequence[dict[str, Any]], *,
                 name: str | None = None):
        if not isinstance(student.memory, LiftoffMemory):
            raise ValueError(f"AdvantageStudent needs a student with the lift-off reading as "
                             f"memory (dagger_planner.py fit --memory liftoff); "
                             f"{student.name!r} has "
                             f"{type(student.memory).__name__ if student.memory else 'none'}")
        if not stages:
            raise ValueError("AdvantageStudent needs at least one stage (a fitted advantage)")
        self.stages = []
        for k, st in enumerate(stages):
            model, scale = st["model"], float(st.get("scale", 1.0))
            if int(model["n_in"]) != int(student.model["n_in"]):
                raise ValueError(f"AdvantageStudent: stage {k}'s advantage takes "
                                 f"{model['n_in']} inputs, the student "
                                 f"{student.model['n_in']}")
            if not (np.isfinite(scale) and 0.0 <= scale <= 2.0):
                raise ValueError(f"AdvantageStudent: stage {k}'s scale must lie in [0, 2], "
                                 f"got {scale}")
            self.stages.append({"model": model, "scale": scale})
        self.student = student
        self.fitted = [_Fitted(st["model"]) for st in self.stages]
        self.name = name or f"{student.name}_advantage"

    @property
    def memory(self):
        """The student's memory (the inputs' lift-off reading)."""
        return self.student.memory

    @property
    def scale(self) -> float:
        """The last stage's scale."""
        return self.stages[-1]["scale"]

    def with_stage(self, model: dict[str, Any], scale: float = 1.0,
                   name: str | None = None) -> AdvantageStudent:
        """This policy with one more stage."""
        return AdvantageStudent(self.student, [*self.stages, {"model": model, "scale": scale}],
                                name=name or self.name)

    def with_scale(self, scale: float, name: str | None = None) -> AdvantageStudent:
        """This policy with the last stage's scale replaced."""
        stages = [dict(st) for st in self.stages]
        stages[-1]["scale"] = float(scale)
        return AdvantageStudent(self.student, stages, name=name or self.name)

    def set_observation_spec(self, spec) -> None:
        self.student.set_observation_spec(spec)

    def reset(self, num_envs: int) -> None:
        self.student.reset(num_envs)

    def parts(self, obs: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """The base profile's actions and the inputs (the memory advances by one step)."""
        return self.student.parts(obs)

    def change(self, x: np.ndarray) -> np.ndarray:
        """The stages' change ``(n,)`` to the student's correction at inputs ``x``."""
        out = np.zeros(len(x))
        for st, fitted in zip(self.stages, self.fitted, strict=True):
            if st["scale"]:
                out += st["scale"] * fitted.best(x)[:, 0]
        return out

    def correction(self, x: np.ndarray) -> np.ndarray:
        """The student's correction and the stages' change at inputs ``x``."""
        return self.student.correction(x) + self.change(x)

    def act(self, obs: np.ndarray) -> np.ndarray:
        b, x = self.student.parts(obs)
        return np.clip(b + self.correction(x), -1.0, 1.0).astype(np.float32)[:, None]

    def save(self, directory: str | Path) -> Path:
        """The student's files and ``advantage.pt`` (the stages and the student's digest) in
        ``directory`` (:func:`~agents.distill.save_beside_student`)."""
        return save_beside_student(self.student, directory, ADVANTAGE_FILE,
                                   {"stages": self.stages})

    @classmethod
    def load(cls, directory: str | Path, name: str | None = None) -> AdvantageStudent:
        name = name or Path(directory).name
        saved, student = load_beside_student(directory, ADVANTAGE_FILE, name)
        return cls(student, saved["stages"], name=name)

    @staticmethod
    def looks_like(path: str | Path) -> bool:
        """Whether ``path`` is a directory saved by :meth:`save`."""
        return DistilledPolicy.looks_like(path) and (Path(path) / ADVANTAGE_FILE).is_file()


def load_student(path: str | Path) -> DistilledPolicy | AdvantageStudent:
    """The student saved in ``path``: an :class:`AdvantageStudent` or a plain
    :class:`~agents.distill.DistilledPolicy`; ValueError naming the path when it is neither."""
    if AdvantageStudent.looks_like(path):
        return AdvantageStudent.load(path)
    if DistilledPolicy.looks_like(path):
        return DistilledPolicy.load(path)
    raise ValueError(f"{path} is not a saved student (a directory with distilled.pt and "
                     f"base.json, and advantage.pt for an advantage student)")


__all__ = ["ADVANTAGE_FILE", "INPUT_NOISE_RANGE", "INPUT_NOISE_UNIT", "SPREAD_POWER_RANGE",
           "AdvantageStudent", "advantage_ensemble", "check_range", "fit_advantage",
           "held_back_scores", "load_student", "per_plan", "plan_samples"]
