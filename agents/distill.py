"""Behaviour cloning and DAgger of the planner: a network that predicts the planner's
correction to a base profile from what the policy sees.

:func:`collect` plans lifts with :class:`baselines.planner.Planner` around a base profile and
keeps ``(observation, correction)`` pairs; :func:`fit` trains a small MLP on them (mean squared
error, Adam, full batch, seeded); :class:`DistilledPolicy` applies
``clip(base(obs) + net(x), -1, 1)`` and is saved to / loaded from a directory
(``distilled.pt``: the weights, the input statistics, the base's family and parameters).

``x`` is the observation, or, with a :class:`LoadMemory`, the observation and the load reading
of the observing planner's estimator run over the lift so far (whether there is one, the mass
relative to the prior mean, the centre-of-mass offset in units of 0.1 m): the memory the
observing planner has and a single observation lacks. :func:`lift_record` flies one lift with
the planner as teacher (and, for DAgger, a student flying it) and keeps what a fit needs.
"""

from __future__ import annotations

import json
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np

from baselines.base import HoistPolicy
from crane_env.io import atomic_path, atomic_write_text
from crane_env.scenario import Scenario


def collect(scenarios: Sequence[Scenario], base: str, planner_kwargs: dict | None = None,
            env_kwargs: dict | None = None) -> tuple[np.ndarray, np.ndarray]:
    """``(obs (N, OBS_DIM), correction (N,))`` of the planner around ``base`` on the lifts."""
    from baselines.planner import Planner

    planner = Planner(base=base, **(planner_kwargs or {}))
    recs = [lift_record(sc, planner, env_kwargs) for sc in scenarios]
    return (np.concatenate([r["observations"] for r in recs]),
            np.concatenate([r["corrections"] for r in recs]))


class LoadMemory:
    """The observing planner's load reading as policy input, one estimator per env row.

    ``params`` (the packed parameters of the crane the policy is for: the fall geometry) and
    ``spreader_mass`` (kg) come from the env at training time and travel with the policy. A row
    restarts its estimator when its lift starts (:func:`baselines.base.lift_starts`)."""

    DIM = 4

    def __init__(self, params: np.ndarray, spreader_mass: float):
        self.params = np.asarray(params, dtype=np.float64).copy()
        self.spreader_mass = float(spreader_mass)
        self.spec = None
        self._est: list = []
        self._last: np.ndarray | None = None

    @classmethod
    def of_env(cls, env) -> LoadMemory:
        """The memory of a :class:`~crane_env.envs.lift_v1.CraneLiftV1Env`'s crane."""
        return cls(env.task.ps[0], env.task.config.container.spreader_mass)

    def set_observation_spec(self, spec) -> None:
        self.spec = spec
        self._last = None

    def reset(self, num_envs: int) -> None:
        self._est = []
        self._last = None

    def features(self, obs: np.ndarray) -> np.ndarray:
        """``(n, 4)``: has a reading (0/1), mass / prior - 1, com x / 0.1 m, com y / 0.1 m."""
        from baselines.base import lift_starts
        from baselines.planner import ScenarioEstimator

        if self.spec is None:
            raise RuntimeError("LoadMemory needs the env's observation spec first "
                               "(set_observation_spec), to read the observation's divisors")
        obs = np.asarray(obs, dtype=np.float64)
        t = self.spec.physical(obs, "time_fraction")
        new = lift_starts(t, self._last)
        if len(self._est) != len(obs):
            self._est = [None] * len(obs)
            new[:] = True
        self._last = t.copy()
        out = np.zeros((len(obs), self.DIM))
        for i, o in enumerate(obs):
            if new[i]:
                self._est[i] = ScenarioEstimator(self.spec, self.params, self.spreader_mass)
                self._est[i].start(o)
            else:
                self._est[i].update(o)
            load = self._est[i].load()
            if load is not None:
                out[i] = (1.0, load[0] / self._est[i].prior_mass - 1.0, load[1] / 0.1,
                          load[2] / 0.1)
        return out

    def to_dict(self) -> dict[str, Any]:
        return {"params": self.params, "spreader_mass": self.spreader_mass}


class LiftoffMemory:
    """The lift-off load estimator's reading as policy input, per env row
    (:class:`baselines.load_estimator.LoadFeatures`: whether there is one, (mass - 22 t) /
    10 t, com x / 5 cm, com y / 5 cm), with :class:`LoadMemory`'s interface. The estimator is
    the shipped one; its digest travels with the policy and another file is refused."""

    DIM = 4

    def __init__(self, sha256: str | None = None):
        from agents.envs import load_estimator
        from baselines.load_estimator import LoadReader

        self.est = load_estimator("default", sha256)
        self._reader = LoadReader(self.est)

    def set_observation_spec(self, spec) -> None:
        self._reader.reset()

    def reset(self, num_envs: int) -> None:
        self._reader.reset()

    def features(self, obs: np.ndarray) -> np.ndarray:
        """``(n, 4)``: the reading of each row's lift so far (zeros before the first)."""
        return self._reader.read(obs)

    def to_dict(self) -> dict[str, Any]:
        return {"kind": "liftoff", "sha256": self.est.sha256}


def mirror_inputs(x: np.ndarray, axis: str) -> np.ndarray:
    """The inputs ``(n, 44)`` of a student with the lift-off reading (the observation and
    :class:`LiftoffMemory`'s four features) for the lift mirrored along ``axis`` (``"x"``,
    ``"y"``, ``"xy"``; :meth:`crane_env.scenario.Scenario.mirrored`): the observation mirrored
    (:func:`crane_env.envs.spec.mirror_observations`), the reading's centre of mass negated
    along the axis, its flag and mass kept. What the student would see on the mirrored lift
    had the reading been reflected with it (the symmetric reading is,
    ``LiftoffLoadEstimator.estimate_batch(..., symmetric=True)``)."""
    from crane_env.envs import spec as S

    x = np.asarray(x, dtype=np.float64)
    if x.ndim != 2 or x.shape[1] != S.OBS_DIM + LiftoffMemory.DIM:
        raise ValueError(f"mirror_inputs: expected inputs (n, {S.OBS_DIM + LiftoffMemory.DIM})"
                         f" (a CraneLift-v1 observation and the lift-off reading), got "
                         f"{x.shape}")
    from baselines.load_estimator import reflection

    # (the reading: its flag, then the load)
    return np.concatenate([S.mirror_observations(x[:, :S.OBS_DIM], axis), x[:, S.OBS_DIM:]
                           * np.concatenate([[1.0], reflection(axis)])], axis=1)


class ShipLookahead:
    """:class:`LiftoffMemory`'s reading and, after it, where the ship (the cell's walls) will
    be: for each axis and look-ahead ``tau`` (the fixed ``TAUS``, and the time the lift would
    take to clear the rim at the present hook speed, at least half the full speed), the
    change of the cell's offset from now, ``amp (sin(phase + w tau) - sin(phase))`` (m), and
    its velocity then, ``amp w cos(phase + w tau)`` (m/s), from the observed amplitude,
    frequency and phase; and that time to the rim itself (s, at most ``TAU_MAX``). All of it
    is a function of the present observation; what it adds is the products and sines a
    network would otherwise have to learn: whether the walls will close in on the container
    when it passes them. Zero where the env does not show the ship's motion."""

    TAUS = (0.5, 1.0, 2.0)
    TAU_MAX = 20.0
    DIM = LiftoffMemory.DIM + 4 * (len(TAUS) + 1) + 1

    def __init__(self, sha256: str | None = None):
        self.inner = LiftoffMemory(sha256)
        self.spec = None

    def set_observation_spec(self, spec) -> None:
        self.inner.set_observation_spec(spec)
        self.spec = spec

    def reset(self, num_envs: int) -> None:
        self.inner.reset(num_envs)

    def ship_features(self, obs: np.ndarray) -> np.ndarray:
        """``(n, DIM - LiftoffMemory.DIM)``: the look-ahead part, on a batch ``obs``."""
        from crane_env.envs.spec import OBS_INDEX

        if self.spec is None:
            raise RuntimeError("ShipLookahead needs the env's observation spec first "
                               "(set_observation_spec)")
        ph = lambda name: self.spec.physical(obs, name)  # noqa: E731
        depth = float(self.spec.divisors[OBS_INDEX["hoist_position"]])
        full = float(self.spec.divisors[OBS_INDEX["hoist_speed"]])
        v = np.maximum(ph("hoist_speed"), 0.5 * full)
        to_rim = np.clip(depth - ph("hoist_position"), 0.0, None) / v
        to_rim = np.minimum(to_rim, self.TAU_MAX)
        taus = [np.full(len(obs), t) for t in self.TAUS] + [to_rim]
        cols = []
        for ax in ("x", "y"):
            amp, w = ph(f"ship_amp_{ax}"), 2.0 * np.pi * ph(f"ship_freq_{ax}")
            sn, cs = ph(f"ship_phase_sin_{ax}"), ph(f"ship_phase_cos_{ax}")
            for tau in taus:
                c, si = np.cos(w * tau), np.sin(w * tau)
                cols.append(amp * (sn * c + cs * si - sn))  # (sin(phase + w tau) - sin(phase))
                cols.append(amp * w * (cs * c - sn * si))  # (cos(phase + w tau))
        cols.append(to_rim)
        return np.stack(cols, axis=1)

    def features(self, obs: np.ndarray) -> np.ndarray:
        """``(n, DIM)``: the lift-off reading, then the look-ahead."""
        obs = np.asarray(obs, dtype=np.float64)
        return np.concatenate([self.inner.features(obs), self.ship_features(obs)], axis=1)

    def to_dict(self) -> dict[str, Any]:
        return {"kind": "liftoff_ship", "sha256": self.inner.est.sha256,
                "taus": list(self.TAUS), "tau_max": self.TAU_MAX}


def reads_prefix(prior: dict[str, Any] | None, mem: dict[str, Any] | None) -> bool:
    """Whether a student with memory ``prior`` (``model["memory"]``) takes the leading
    inputs of one with memory ``mem``: the same memory, or ``mem`` a :class:`ShipLookahead`
    whose lift-off reading is ``prior``'s (its features follow that reading's)."""
    if same_memory(prior, mem):
        return True
    return (mem is not None and prior is not None and mem.get("kind") == "liftoff_ship"
            and prior.get("kind") == "liftoff" and prior.get("sha256") == mem.get("sha256"))


def memory_from_dict(mem: dict[str, Any] | None):
    """The memory a saved model names (``model["memory"]``), or None."""
    if mem is None:
        return None
    if mem.get("kind") == "liftoff":
        return LiftoffMemory(mem["sha256"])
    if mem.get("kind") == "liftoff_ship":
        if (tuple(mem.get("taus", ())) != ShipLookahead.TAUS
                or mem.get("tau_max") != ShipLookahead.TAU_MAX):
            raise ValueError(f"a ship look-ahead memory with look-aheads {mem.get('taus')} "
                             f"and tau_max {mem.get('tau_max')}; this version computes "
                             f"{list(ShipLookahead.TAUS)} and {ShipLookahead.TAU_MAX}")
        return ShipLookahead(mem["sha256"])
    if mem.get("kind") == "forecast":
        from agents.forecast import ForecastMemory

        return ForecastMemory.from_dict(mem)
    return LoadMemory(mem["params"], mem["spreader_mass"])


def memory_key(mem: dict[str, Any] | None) -> str:
    """A saved memory's settings (``model["memory"]``, a memory's ``to_dict()``) as one
    canonical string: equal for memories that give the same inputs."""
    return json.dumps(mem, sort_keys=True, default=lambda v: np.asarray(v).tolist())


def same_memory(a: dict[str, Any] | None, b: dict[str, Any] | None) -> bool:
    """Whether two saved memories (``model["memory"]``) give the same inputs."""
    return memory_key(a) == memory_key(b)


def inputs(observations: np.ndarray, memory: Any,
           actions: np.ndarray | None = None) -> np.ndarray:
    """The network's input over one lift's observations, in order (what the policy sees).
    ``actions``: the actions applied on them, for a memory that must be told them (one with
    a ``record`` method, :class:`agents.forecast.ForecastMemory`)."""
    obs = np.asarray(observations, dtype=np.float64)
    if memory is None:
        return obs
    memory.reset(1)
    told = hasattr(memory, "record")
    if told and (actions is None or len(actions) != len(obs)):
        raise ValueError(f"inputs: this memory must be told the {len(obs)} actions applied on "
                         f"the observations; got "
                         f"{'none' if actions is None else len(actions)}")
    feats = []
    for k, o in enumerate(obs):
        feats.append(memory.features(o[None]))
        if told:
            memory.record(np.asarray(actions[k:k + 1], dtype=np.float32))
    return np.concatenate([obs, np.concatenate(feats)], axis=1)


def lift_record(scenario: Scenario, planner, env_kwargs: dict | None = None,
                student: HoistPolicy | None = None, beta: float = 1.0,
                mix_seed: int = 0) -> dict[str, np.ndarray]:
    """One lift with ``planner`` as teacher (flown by ``student`` but for a fraction ``beta``
    of the replanning periods, when given): the observations, the planner's corrections to its
    base on them (``corrections``: those of the plan it follows; ``best_corrections`` and
    ``elite_corrections``: its best plan's and its last elite's mean's; ``stakes``: what its
    plan there gains in its model over no change, see :func:`~baselines.planner.plan_lift`),
    the applied actions and the lift's F+C (kJ) and time (s)."""
    from baselines.planner import FOLLOW, plan_lift

    if planner.base is None:
        raise ValueError("lift_record needs a planner with a base profile (its corrections "
                         "are what the network learns)")
    out = plan_lift(scenario, planner, env_kwargs, act_with=student, beta=beta,
                    mix_seed=mix_seed)
    info = out["info"]
    return {"observations": out["observations"].astype(np.float32),
            "corrections": out["teacher_actions"] - out["base_actions"],
            **{f"{f}_corrections": out[f"{f}_actions"] - out["base_actions"]
               for f in FOLLOW},
            "stakes": out["stakes"],
            **{k: out[k] for k in ("plan_at", "plan_levels", "plan_returns")},
            "actions": out["actions"], "base_actions": out["base_actions"],
            "fc_energy": np.float64(info["ep_fc_energy"] / 1e3),
            "lift_time": np.float64(info["ep_lift_time"]),
            "success": np.bool_(info["is_success"]),
            "wall_time": np.float64(out["wall_time"])}


#: the hidden layers' activations a network may use
ACTIVATIONS = ("tanh", "silu")


def planner_round(cache: str | Path, rnd: int, count: int | None = None,
                  at_least: int = 1) -> list[Path]:
    """The lift records (``<cache>/round<rnd>/lift_*.npz``, in lift order, the first ``count``)
    of a DAgger round the planner flew alone; ValueError naming what is wrong when the round
    holds fewer than ``at_least`` records or was flown by a student (its ``collect.json``)."""
    directory = Path(cache) / f"round{rnd}"
    files = sorted(directory.glob("lift_*.npz"))[:count]
    if len(files) < max(1, at_least):
        raise ValueError(f"{directory} holds no lift records" if not files else
                         f"{directory} holds {len(files)} lift records; at least {at_least} "
                         f"are needed")
    meta = directory / "collect.json"
    if meta.exists() and json.loads(meta.read_text()).get("student") is not None:
        raise ValueError(f"round {rnd} was flown by a student, not the planner")
    return files


def _net(n_in: int, hidden: int, limit: float, layers: int = 2, activation: str = "tanh"):
    import torch.nn as nn

    if activation not in ACTIVATIONS:
        raise ValueError(f"activation must be one of {', '.join(ACTIVATIONS)}, got "
                         f"{activation!r}")
    act = nn.Tanh if activation == "tanh" else nn.SiLU

    class Net(nn.Module):
        def __init__(self):
            super().__init__()
            mods, n = [], n_in
            for _ in range(layers):
                mods += [nn.Linear(n, hidden), act()]
                n = hidden
            self.body = nn.Sequential(*mods, nn.Linear(n, 1), nn.Tanh())
            self.limit = limit

        def forward(self, x):
            return self.limit * self.body(x)[:, 0]

    return Net()


def check_fit_settings(*, hidden: int = 64, epochs: int = 1500, layers: int = 2,
                       activation: str = "tanh", batch_size: int | None = None,
                       lr: float = 3e-3) -> None:
    """ValueError naming the first of :func:`fit`'s network and training settings that is
    not allowed (so that a caller can refuse them before it builds the samples)."""
    for name, v in (("hidden", hidden), ("epochs", epochs), ("layers", layers)):
        if not (isinstance(v, (int, np.integer)) and v >= 1):
            raise ValueError(f"fit: {name} must be a positive integer, got {v!r}")
    if activation not in ACTIVATIONS:
        raise ValueError(f"fit: activation must be one of {', '.join(ACTIVATIONS)}, got "
                         f"{activation!r}")
    if batch_size is not None and not (isinstance(batch_size, (int, np.integer))
                                       and batch_size >= 1):
        raise ValueError(f"fit: batch_size must be a positive integer or None (full batch), "
                         f"got {batch_size!r}")
    if not (isinstance(lr, (int, float)) and np.isfinite(lr) and lr > 0):
        raise ValueError(f"fit: lr must be a positive rate, got {lr!r}")


def fit(x: np.ndarray, y: np.ndarray, *, limit: float = 0.3, hidden: int = 64,
        epochs: int = 1500, lr: float = 3e-3, seed: int = 0,
        weight_decay: float = 0.0, sample_weight: np.ndarray | None = None,
        layers: int = 2, activation: str = "tanh",
        batch_size: int | None = None) -> dict[str, Any]:
    """Train the correction network; returns its state (weights, statistics, settings).
    ``weight_decay`` > 0 trains with AdamW and that decoupled decay; ``sample_weight`` (n,),
    non-negative, weighs each sample's squared error (the loss is their weighted mean).
    ``layers`` hidden layers of ``hidden`` units with ``activation`` (``tanh`` or ``silu``).
    ``batch_size`` None: full-batch steps at a constant rate ``lr``, one per epoch; a number:
    each epoch one pass over the samples in seeded random minibatches of that size, the rate
    falling from ``lr`` to 0 on a cosine over all the steps."""
    import torch

    check_fit_settings(hidden=hidden, epochs=epochs, layers=layers, activation=activation,
                       batch_size=batch_size, lr=lr)
    if sample_weight is not None:
        sample_weight = np.asarray(sample_weight, dtype=np.float64)
        if (sample_weight.shape != (len(x),) or not np.all(np.isfinite(sample_weight))
                or np.any(sample_weight < 0) or sample_weight.sum() <= 0):
            raise ValueError(f"fit: sample_weight must be {len(x)} finite non-negative weights "
                             f"with a positive sum, got shape {sample_weight.shape}")
    torch.manual_seed(seed)
    mean = x.mean(axis=0)
    std = x.std(axis=0) + 1e-6
    xt = torch.as_tensor((x - mean) / std, dtype=torch.float32)
    yt = torch.as_tensor(np.clip(y, -limit, limit), dtype=torch.float32)
    wt = torch.as_tensor(np.ones(len(x)) if sample_weight is None
                         else sample_weight / sample_weight.mean(), dtype=torch.float32)
    net = _net(x.shape[1], hidden, limit, layers, activation)
    opt = (torch.optim.AdamW(net.parameters(), lr=lr, weight_decay=weight_decay)
           if weight_decay > 0 else torch.optim.Adam(net.parameters(), lr=lr))
    if batch_size is None:
        for _ in range(epochs):
            opt.zero_grad()
            loss = torch.mean(wt * (net(xt) - yt) ** 2)
            loss.backward()
            opt.step()
    else:
        minibatch_steps(opt, len(x), epochs, batch_size, seed,
                        lambda idx: torch.mean(wt[idx] * (net(xt[idx]) - yt[idx]) ** 2))
        with torch.no_grad():
            loss = torch.mean(wt * (net(xt) - yt) ** 2)
    return {"state": {k: v.detach().clone() for k, v in net.state_dict().items()},
            "mean": mean, "std": std, "limit": limit, "hidden": hidden, "layers": int(layers),
            "activation": activation,
            "n_in": int(x.shape[1]), "loss": float(loss.detach()), "samples": int(len(x)),
            "target_var": _wvar(np.clip(y, -limit, limit), wt.numpy().astype(np.float64))}


def minibatch_steps(opt, n: int, epochs: int, batch_size: int, seed: int, loss_of) -> None:
    """``epochs`` passes over ``n`` samples in seeded random minibatches of ``batch_size``
    (the last partial one dropped), one step of ``opt`` on ``loss_of(indices)`` each, the
    rate falling from its start to 0 on a cosine over all the steps."""
    import torch

    per_epoch = max(1, n // batch_size)
    sched = torch.optim.lr_scheduler.CosineAnnealingLR(opt, epochs * per_epoch)
    gen = torch.Generator().manual_seed(seed)
    for _ in range(epochs):
        perm = torch.randperm(n, generator=gen)
        for b in range(per_epoch):
            opt.zero_grad()
            loss_of(perm[b * batch_size:(b + 1) * batch_size]).backward()
            opt.step()
            sched.step()


def save_beside_student(student: DistilledPolicy, directory: str | Path, filename: str,
                        payload: dict[str, Any]) -> Path:
    """``student``'s files and ``filename`` (``payload`` with the digest of the student's
    ``distilled.pt`` as ``student_sha256``) in ``directory``, each written to a temporary
    directory there and then renamed into it: a policy built on a saved student."""
    import torch

    from crane_env.io import atomic_dir, file_sha256

    directory = Path(directory)
    with atomic_dir(directory) as tmp:  # (the files land together, each renamed in)
        student.save(tmp)
        torch.save(dict(payload, student_sha256=file_sha256(tmp / "distilled.pt")),
                   tmp / filename)
    return directory


def load_beside_student(directory: str | Path, filename: str,
                        name: str) -> tuple[dict[str, Any], DistilledPolicy]:
    """What :func:`save_beside_student` wrote: the payload and the student (named
    ``"<name> student"``); ValueError when the student is not the one the payload was
    made on (its digest)."""
    import torch

    from crane_env.io import file_sha256

    directory = Path(directory)
    saved = torch.load(directory / filename, weights_only=False)
    digest = file_sha256(directory / "distilled.pt")
    if saved.get("student_sha256") != digest:
        raise ValueError(f"{directory / filename} was fitted on the student of digest "
                         f"{str(saved.get('student_sha256'))[:12]}..., but "
                         f"{directory / 'distilled.pt'} is {digest[:12]}...")
    return saved, DistilledPolicy.load(directory, name=f"{name} student")


def _wvar(y: np.ndarray, w: np.ndarray) -> float:
    """The ``w``-weighted variance of ``y`` (``np.var`` for equal weights)."""
    m = np.average(y, weights=w)
    return float(np.average((y - m) ** 2, weights=w))


def _load_net(model: dict[str, Any]):
    """The fitted network of ``model`` (a :func:`fit` result), in evaluation mode."""
    # (models saved before ``layers`` and ``activation`` existed: two tanh layers)
    net = _net(model["n_in"], model["hidden"], model["limit"], model.get("layers", 2),
               model.get("activation", "tanh"))
    net.load_state_dict(model["state"])
    net.eval()
    return net


def _apply(net, model: dict[str, Any], x: np.ndarray) -> np.ndarray:
    """``net``'s corrections on raw inputs ``x`` (n, n_in), standardised as in the fit."""
    import torch

    with torch.no_grad():
        return net(torch.as_tensor((x - model["mean"]) / model["std"],
                                   dtype=torch.float32)).numpy().astype(np.float64)


def predict(model: dict[str, Any], x: np.ndarray) -> np.ndarray:
    """The fitted network's corrections on inputs ``x`` (n, n_in); an :func:`ensemble`'s
    mean correction; plus its ``prior``'s (a residual fit on a student, see
    :class:`DistilledPolicy`)."""
    members = model["members"] if "members" in model else [model]
    out = np.mean([_apply(_load_net(m), m, x) for m in members], axis=0)
    if "prior" in model:  # (on its leading inputs, see reads_prefix)
        out = out + predict(model["prior"], x[:, :int(model["prior"]["n_in"])])
    return out


def ensemble(models: Sequence[dict[str, Any]]) -> dict[str, Any]:
    """One model whose correction is the mean of ``models``' (each a :func:`fit` result, or a
    saved student's ``model``, ensembles flattened into their members). The members must take
    the same inputs (count and load reading); the first member's ``training`` is kept, the
    others' under ``members_training``."""
    flat: list[dict[str, Any]] = []
    if any("prior" in m for m in models):
        raise ValueError("ensemble: a residual student (a model with a prior) cannot be a "
                         "member; fit the ensemble's members on the prior instead")
    for m in models:
        flat += list(m["members"]) if "members" in m else [m]
    if not flat:
        raise ValueError("ensemble: no member models given")
    mem = [m.get("memory") for m in models]
    n_in = {int(m["n_in"]) for m in flat}
    if len(n_in) != 1 or any(x != mem[0] for x in mem):
        raise ValueError(f"ensemble: the members must take the same inputs; got input counts "
                         f"{sorted(n_in)} and load readings {mem}")
    out: dict[str, Any] = {"members": [{k: v for k, v in m.items() if k not in (
        "memory", "training", "members_training")} for m in flat],
        "n_in": n_in.pop(), "hidden": flat[0]["hidden"],
        "limit": max(float(m["limit"]) for m in flat)}
    if mem[0] is not None:
        out["memory"] = mem[0]
    if "training" in models[0]:
        out["training"] = models[0]["training"]
    out["members_training"] = [m.get("training") for m in models]
    return out


class DistilledPolicy(HoistPolicy):
    """``clip(base(obs) + net(x), -1, 1)`` on ``CraneLift-v1`` observations; ``x`` is the
    observation, and the load reading of a :class:`LoadMemory` when the model has one
    (``model["memory"]``). For an :func:`ensemble` model ``net(x)`` is the mean of its
    members' corrections. A model with a ``prior`` (another student's model on the same
    inputs, or on their leading part, see :func:`reads_prefix`; ``dagger_planner.py fit
    --residual-of``) adds the prior's correction to its own: ``net(x) = prior(x) +
    residual(x)``."""

    def __init__(self, model: dict[str, Any], base_family: str, base_params: dict[str, float],
                 name: str = "bc_planner"):
        from baselines.tuning_v1 import make_profile

        self.name = name
        self.model = model
        self.base_family, self.base_params = base_family, dict(base_params)
        self.base = make_profile(base_family, base_params)
        self.memory = memory_from_dict(model.get("memory"))
        self.members = list(model["members"]) if "members" in model else [model]
        self.nets = [_load_net(m) for m in self.members]
        self.prior = (None if "prior" not in model else
                      DistilledPolicy(model["prior"], base_family, base_params,
                                      name=f"{name} prior"))
        if self.prior is not None and not reads_prefix(model["prior"].get("memory"),
                                                       model.get("memory")):
            raise ValueError(f"{name}: the prior student takes other inputs (memory "
                             f"{model['prior'].get('memory', {}).get('kind')!r}, not "
                             f"{model.get('memory', {}).get('kind')!r})")

    def set_observation_spec(self, spec) -> None:
        self.base.set_observation_spec(spec)
        if self.memory is not None:
            self.memory.set_observation_spec(spec)

    def reset(self, num_envs: int) -> None:
        self.base.reset(num_envs)
        if self.memory is not None:
            self.memory.reset(num_envs)

    def correction(self, x: np.ndarray) -> np.ndarray:
        """The network's corrections ``(n,)`` on inputs ``x`` ``(n, n_in)`` (the observation
        and the memory's features), the members' mean for an ensemble."""
        out = np.mean([_apply(net, m, x) for net, m in
                       zip(self.nets, self.members, strict=True)], axis=0)
        if self.prior is None:
            return out
        return out + self.prior.correction(x[:, :int(self.prior.model["n_in"])])

    def parts(self, obs: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """The base profile's actions ``(n,)`` and the network's inputs ``(n, n_in)`` on a
        batch of observations (the memory advances by one step)."""
        obs = np.asarray(obs, dtype=np.float64)
        b = np.asarray(self.base.act(obs), dtype=np.float64)[:, 0]
        x = obs if self.memory is None else np.concatenate([obs, self.memory.features(obs)],
                                                           axis=1)
        if x.shape[1] != self.model["n_in"]:
            raise ValueError(f"{self.name}: the network takes {self.model['n_in']} inputs, "
                             f"got {x.shape[1]} (a CraneLift-v1 observation of "
                             f"{obs.shape[1]} elements; is this the env it was trained on?)")
        return b, x

    def act(self, obs: np.ndarray) -> np.ndarray:
        b, x = self.parts(obs)
        corr = self.correction(x)
        out = np.clip(b + corr, -1.0, 1.0).astype(np.float32)[:, None]
        if hasattr(self.memory, "record"):  # (a model forecast runs on the applied actions)
            self.memory.record(out[:, 0])
        return out

    def save(self, directory: str | Path) -> Path:
        import torch

        directory = Path(directory)
        directory.mkdir(parents=True, exist_ok=True)
        with atomic_path(directory / "distilled.pt") as tmp:
            torch.save(self.model, tmp)
        atomic_write_text(directory / "base.json", json.dumps(
            {"family": self.base_family, "params": self.base_params}, indent=2) + "\n")
        return directory

    @classmethod
    def load(cls, directory: str | Path, name: str | None = None) -> DistilledPolicy:
        import torch

        directory = Path(directory)
        model = torch.load(directory / "distilled.pt", weights_only=False)
        base = json.loads((directory / "base.json").read_text())
        return cls(model, base["family"], base["params"], name=name or directory.name)

    @staticmethod
    def looks_like(path: str | Path) -> bool:
        """Whether ``path`` is a directory saved by :meth:`save`."""
        p = Path(path)
        return (p / "distilled.pt").is_file() and (p / "base.json").is_file()


__all__ = ["DistilledPolicy", "LiftoffMemory", "LoadMemory", "collect", "ensemble", "fit", "inputs",
           "load_beside_student", "minibatch_steps", "mirror_inputs", "save_beside_student",
           "check_fit_settings", "lift_record", "memory_key", "planner_round", "predict",
           "same_memory"]
