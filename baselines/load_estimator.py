"""A lift-off load estimator for ``CraneLift-v1``: the container's mass and centre-of-mass
offset read from the first second or so of the observation, while the load comes off the hold
floor.

The observing planner's :class:`~baselines.planner.ScenarioEstimator` reads the load from the
static force and moment balances of the fall tensions once the box hangs steadily, and
averages over its swing: its first sample comes at 0.7-0.9 s and its reading settles over
about 2 s. The planner ablations (docs/agents.md) show that the saving is decided in the half
second after the take-up and needs the centre of mass to about 2 mm by then. This estimator
learns the inverse map instead: for each control step ``k`` of ``steps`` (default 0.3-1.5 s)
a network maps the observations of steps ``0..k`` (the raw observation plus the rope-split
ratios of the fall tensions) to ``(mass, com x, com y)``, fitted by least squares on simulated
lifts of the training distribution flown by the best fixed profile with random smooth
corrections (``scripts/fit_load_estimator.py``; the seeds, the profile and the validation
errors per step are stored in the file). After its last step the estimate stays at that
step's. It is the same estimator for every lift: no per-lift model fitting, one matrix
product per call.

It only reads what a policy sees, so an agent may use it too. Its validity is the training
setting: the config, the control period and the fidelity it was fitted with (checked by
:meth:`LiftoffLoadEstimator.check`), lifts flown near the base profile, and the default
scenario distribution.

    est = LiftoffLoadEstimator()                 # the shipped fit, baselines/load_estimator.npz
    mass, cx, cy = est.estimate(observations)    # (k + 1, 40) observations since the reset
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

import numpy as np

from crane_env.envs import spec as S

#: the shipped fit (``scripts/fit_load_estimator.py``)
DEFAULT_PATH = Path(__file__).with_name("load_estimator.npz")
#: output scales of the networks: com x and y in units of 5 cm, the mass about 22 t in 10 t
MASS_CENTRE, MASS_SCALE, COM_SCALE = 22000.0, 10000.0, 0.05

_T = slice(2, 6)  # the four fall tensions in the observation (crane_env.envs.spec)
#: the arrays of one step's network, in the order :func:`fit_step` returns them
_ARRAYS = ("mu", "sd", "wl", "bl", "w1", "b1", "w2", "b2", "w3", "b3")


def setting(task: Any) -> np.ndarray:
    """The config's packed parameters with the default scenario: what the estimator's
    validity depends on besides the control period and the fidelity."""
    from crane_env.packing import pack_params
    from crane_env.scenario import Scenario

    return pack_params(task.config, Scenario())


def step_features(obs: np.ndarray) -> np.ndarray:
    """Per-step inputs ``(..., 44)`` from observations ``(..., 40)``: the observation, the
    share of the tension difference between the ropes (rope 0 minus rope 1; the X moment) and
    between the -y and +y falls (the Y moment) in the total, and the two differences."""
    obs = np.asarray(obs, dtype=np.float64)
    if obs.shape[-1] != len(S.OBS_NAMES):
        raise ValueError(f"step_features: observations have {obs.shape[-1]} elements; "
                         f"CraneLift-v1's have {len(S.OBS_NAMES)}")
    ten = obs[..., _T]
    total = ten.sum(-1, keepdims=True) + 1e-6
    dx = (ten[..., 0:1] + ten[..., 1:2]) - (ten[..., 2:3] + ten[..., 3:4])
    dy = (ten[..., 0:1] - ten[..., 1:2]) + (ten[..., 2:3] - ten[..., 3:4])
    return np.concatenate([obs, dx / total, dy / total, dx, dy], axis=-1)


def targets(truth: np.ndarray) -> np.ndarray:
    """Network outputs ``(n, 3)`` for true loads ``(n, 3)`` (mass kg, com x m, com y m)."""
    truth = np.asarray(truth, dtype=np.float64)
    return np.stack([(truth[:, 0] - MASS_CENTRE) / MASS_SCALE, truth[:, 1] / COM_SCALE,
                     truth[:, 2] / COM_SCALE], axis=1)


def from_targets(out: np.ndarray) -> np.ndarray:
    """The loads ``(n, 3)`` (mass kg clipped to the Scenario's 500-60 000, com x and y in m)
    for network outputs ``(n, 3)``."""
    out = np.asarray(out, dtype=np.float64)
    return np.stack([np.clip(MASS_CENTRE + MASS_SCALE * out[:, 0], 500.0, 60000.0),
                     COM_SCALE * out[:, 1], COM_SCALE * out[:, 2]], axis=1)


def reflection(axis: str) -> np.ndarray:
    """The signs ``(3,)`` that reflect a load (mass, com x, com y; or :func:`targets`' units)
    along ``axis`` (:data:`crane_env.envs.spec.MIRRORS`)."""
    return np.array([1.0, -1.0 if "x" in axis else 1.0, -1.0 if "y" in axis else 1.0])


class LiftoffLoadEstimator:
    """The fitted estimator in ``path`` (an ``.npz`` written by :func:`save`)."""

    def __init__(self, path: str | Path = DEFAULT_PATH):
        path = Path(path)
        if not path.is_file():
            raise FileNotFoundError(f"no load estimator at {path}; fit one with "
                                    f"scripts/fit_load_estimator.py")
        from crane_env.io import file_sha256

        #: the file's digest (an agent trained on this estimator records it)
        self.sha256 = file_sha256(path)
        with np.load(path, allow_pickle=False) as z:
            self.steps = tuple(int(k) for k in z["steps"])
            self.meta = {k[5:]: z[k].item() if z[k].ndim == 0 else z[k].copy()
                         for k in z.files if k.startswith("meta_")}
            self._nets = {k: [z[f"s{k}_{n}"].astype(np.float64) for n in _ARRAYS]
                          for k in self.steps}
        self.path = path

    def check(self, task: Any) -> None:
        """Raise ValueError unless ``task`` (a :class:`~crane_env.envs.lift_v1.LiftTaskV1`)
        runs the setting this estimator was fitted in: the control period, the fidelity and
        the config (its parameters packed with the default scenario)."""
        want_cp, want_fid = float(self.meta["control_period"]), str(self.meta["fidelity"])
        same_config = np.allclose(setting(task), self.meta["params"], rtol=1e-12, atol=0.0)
        if not (abs(task.control_period - want_cp) < 1e-9 and str(task.fidelity) == want_fid
                and same_config):
            raise ValueError(f"the load estimator {self.path} was fitted with a control period "
                             f"of {want_cp} s, fidelity {want_fid!r} and its own config's "
                             f"parameters; this env has {task.control_period} s, fidelity "
                             f"{task.fidelity!r}" + ("" if same_config else " and another config")
                             + " (fit one for it with scripts/fit_load_estimator.py)")

    def estimate_batch(self, obs: np.ndarray, symmetric: bool = False) -> np.ndarray | None:
        """Loads ``(n, 3)`` (mass kg, com x m, com y m) from ``obs`` ``(n, k + 1, 40)``, the
        observations from the reset to step ``k``; None before the first fitted step.

        ``symmetric``: the mean of the estimates of the lift and of its three mirror images
        (:func:`crane_env.envs.spec.mirror_observations` along x, y and both, each estimate
        reflected back). The crane is symmetric about both planes, so the true load's
        reflection is the mirrored lift's load, but the fitted networks are not: their
        estimates of a lift and of its image differ by up to a few millimetres. Their mean
        is exactly equivariant, and closer to the true centre of mass at every step
        (``scripts/load_estimator_mirror.py``); four times the work."""
        obs = np.asarray(obs)
        k = obs.shape[1] - 1
        if k < self.steps[0]:
            return None
        k = max(s for s in self.steps if s <= k)
        out = self._net_out(k, obs)
        if symmetric:
            out = np.mean([out] + [self._net_out(k, S.mirror_observations(obs, m))
                                   * reflection(m) for m in S.MIRRORS], axis=0)
        return from_targets(out)

    def _net_out(self, k: int, obs: np.ndarray) -> np.ndarray:
        """Step ``k``'s network outputs ``(n, 3)`` (:func:`targets`' units) on ``obs``."""
        mu, sd, wl, bl, w1, b1, w2, b2, w3, b3 = self._nets[k]
        x = (step_features(obs[:, :k + 1]).reshape(len(obs), -1) - mu) / sd
        h = np.tanh(np.tanh(x @ w1 + b1) @ w2 + b2)
        return x @ wl + bl + h @ w3 + b3

    def estimate(self, history: Sequence[np.ndarray] | np.ndarray,
                 symmetric: bool = False) -> np.ndarray | None:
        """The load ``(mass kg, com x m, com y m)`` from one lift's observations since the
        reset (``(k + 1, 40)``); None before the first fitted step. ``symmetric``: see
        :meth:`estimate_batch`."""
        out = self.estimate_batch(np.asarray(history)[None], symmetric)
        return None if out is None else out[0]


class LoadFeatures:
    """The estimator's reading as inputs of a policy, for a batch of ``n`` lifts: call
    :meth:`start` with the reset's observations of some rows, :meth:`push` with every later
    batch, and read :meth:`features`: per row, whether there is an estimate yet (1 or 0) and
    the estimate in the networks' output scales ((mass - 22 t) / 10 t, com x / 5 cm,
    com y / 5 cm), zeros before the first fitted step. ``symmetric``: the mean over the
    lift's mirror images (:meth:`LiftoffLoadEstimator.estimate_batch`)."""

    #: the number of features per row
    SIZE = 4

    def __init__(self, estimator: LiftoffLoadEstimator, n: int, symmetric: bool = False):
        self.est = estimator
        self.symmetric = bool(symmetric)  # (LiftoffLoadEstimator.estimate_batch's)
        self.depth = estimator.steps[-1] + 1  # the observations the last network reads
        self.hist = np.zeros((int(n), self.depth, len(S.OBS_NAMES)), dtype=np.float64)
        self.count = np.zeros(int(n), dtype=np.int64)
        self._out = np.zeros((int(n), self.SIZE))
        self._fresh = np.ones(int(n), dtype=bool)  # rows whose features need computing

    def start(self, rows: np.ndarray, obs: np.ndarray) -> None:
        """New lifts in ``rows`` (indices or a mask); ``obs`` their reset observations (one
        per row named)."""
        rows = np.flatnonzero(rows) if np.asarray(rows).dtype == bool else np.asarray(rows)
        self.count[rows] = 1
        self.hist[rows, 0] = obs
        self._fresh[rows] = True

    def push(self, obs: np.ndarray, rows: np.ndarray | None = None) -> None:
        """The next observation of every row (``obs`` ``(n, 40)``), taken by ``rows`` only
        (indices or a mask) when given."""
        rows = np.arange(len(self.count)) if rows is None else (
            np.flatnonzero(rows) if np.asarray(rows).dtype == bool else np.asarray(rows))
        grow = rows[self.count[rows] < self.depth]
        self.hist[grow, self.count[grow]] = np.asarray(obs)[grow]
        self.count[grow] += 1
        self._fresh[grow] = True

    def features(self) -> np.ndarray:
        """``(n, 4)``: see the class docstring."""
        for c in np.unique(self.count[self._fresh]):
            rows = np.flatnonzero(self._fresh & (self.count == c))
            out = (self.est.estimate_batch(self.hist[rows, :c], self.symmetric) if c > 0
                   else None)
            if out is None:
                self._out[rows] = 0.0
            else:
                self._out[rows, 0] = 1.0
                self._out[rows, 1:] = targets(out)
        self._fresh[:] = False
        return self._out.copy()


class LoadReader:
    """:class:`LoadFeatures` for a policy that sees only batches of observations: a row's lift
    starts where its time fraction goes back or is 0 (:func:`baselines.base.lift_starts`), on
    the first batch after :meth:`reset` and when the batch size changes."""

    def __init__(self, estimator: LiftoffLoadEstimator, symmetric: bool = False):
        self.est = estimator
        self.symmetric = bool(symmetric)
        self.reset()

    def reset(self) -> None:
        self._f: LoadFeatures | None = None
        self._last: np.ndarray | None = None

    def read(self, obs: np.ndarray) -> np.ndarray:
        """``(n, 4)``: each row's reading of its lift so far, ``obs`` ``(n, 40)`` included."""
        from baselines.base import lift_starts

        obs = np.asarray(obs, dtype=np.float64)
        t = obs[:, S.OBS_INDEX["time_fraction"]]
        if self._f is None or len(self._f.count) != len(obs):
            self._f, self._last = LoadFeatures(self.est, len(obs), self.symmetric), None
        new = lift_starts(t, self._last)
        self._f.push(obs, ~new)
        if new.any():
            self._f.start(new, obs[new])
        self._last = t.copy()
        return self._f.features()


_CACHE: dict[tuple[str, int, int], LiftoffLoadEstimator] = {}


def load(path: str | Path = DEFAULT_PATH) -> LiftoffLoadEstimator:
    """The estimator in ``path`` (``"default"``: the shipped fit), read once per process
    (again when the file changed)."""
    path = DEFAULT_PATH if str(path) == "default" else Path(path)
    st = path.stat() if path.is_file() else None
    key = (str(path.resolve()), st.st_mtime_ns if st else 0, st.st_size if st else 0)
    if key not in _CACHE:
        _CACHE[key] = LiftoffLoadEstimator(path)
    return _CACHE[key]


def lift_traces(n: int, seed: int, steps: int, *, base: str = "tuned_v1_friction",
                jitter: float = 0.3, env_kwargs: Mapping[str, Any] | None = None
                ) -> tuple[np.ndarray, np.ndarray]:
    """Simulated training data: ``n`` lifts drawn from the default distribution (scenario
    ``i`` with seed ``seed + i``), flown for ``steps`` control steps by ``base`` plus a smooth
    correction (linear between 4 knots over the window, uniform in ``[-a, a]`` with ``a``
    drawn per lift from U(0, ``jitter``)); returns the observations ``(n, steps + 1, 40)``
    and the true loads ``(n, 3)`` (mass kg, com x m, com y m)."""
    from baselines.base import as_policy
    from baselines.scenario_sets import drawn
    from crane_env.envs.lift_v1 import LiftTaskV1

    scen = drawn(n, seed)
    task = LiftTaskV1(n, parallel=False, **dict(env_kwargs or {}))
    task.reset(range(n), scen)
    pol = as_policy(base)
    pol.reset(n)
    if hasattr(pol, "set_observation_spec"):
        pol.set_observation_spec(task.observation_spec())
    rng = np.random.default_rng(seed)
    knots = rng.uniform(-1.0, 1.0, (n, 4)) * rng.uniform(0.0, jitter, (n, 1))
    obs = [task.obs.copy()]
    alive = np.ones(n, dtype=bool)
    for k in range(steps):
        x = 3.0 * k / max(1, steps - 1)
        i = min(int(x), 2)
        d = knots[:, i] * (1.0 + i - x) + knots[:, i + 1] * (x - i)
        a = np.clip(pol.act(task.obs)[:, 0] + d, -1.0, 1.0)
        alive &= ~task.step(np.where(alive, a, 0.0))
        obs.append(task.obs.copy())
    truth = np.array([[s.cargo_mass, s.com_offset[0], s.com_offset[1]] for s in scen])
    keep = alive | (task.steps >= steps)  # (a lift over within the window says nothing)
    return np.array(obs).transpose(1, 0, 2)[keep], truth[keep]


def fit_step(obs: np.ndarray, truth: np.ndarray, k: int, *, hidden: int = 256,
             epochs: int = 60, seed: int = 0, lr: float = 2e-3, batch: int = 512
             ) -> list[np.ndarray]:
    """Fit the network of step ``k``: a linear map plus two tanh layers of ``hidden`` units
    on the normalised inputs of steps ``0..k``, mean squared error on :func:`targets`
    (AdamW, cosine learning rate); returns its arrays (as stored by :func:`save`)."""
    import torch

    torch.manual_seed(seed)
    x = step_features(obs[:, :k + 1]).reshape(len(obs), -1)
    mu, sd = x.mean(0), x.std(0) + 1e-6
    xt = torch.tensor((x - mu) / sd, dtype=torch.float32)
    yt = torch.tensor(targets(truth), dtype=torch.float32)
    lin = torch.nn.Linear(x.shape[1], 3)
    mlp = torch.nn.Sequential(torch.nn.Linear(x.shape[1], hidden), torch.nn.Tanh(),
                              torch.nn.Linear(hidden, hidden), torch.nn.Tanh(),
                              torch.nn.Linear(hidden, 3))
    params = list(lin.parameters()) + list(mlp.parameters())
    opt = torch.optim.AdamW(params, lr, weight_decay=1e-4)
    sched = torch.optim.lr_scheduler.CosineAnnealingLR(opt, epochs)
    gen = torch.Generator().manual_seed(seed)
    for _ in range(epochs):
        perm = torch.randperm(len(xt), generator=gen)
        for b in range(0, len(xt), batch):
            i = perm[b:b + batch]
            loss = ((lin(xt[i]) + mlp(xt[i]) - yt[i]) ** 2).mean()
            opt.zero_grad()
            loss.backward()
            opt.step()
        sched.step()

    def arr(t):
        return t.detach().numpy().astype(np.float64)

    return [mu, sd, arr(lin.weight).T, arr(lin.bias), arr(mlp[0].weight).T, arr(mlp[0].bias),
            arr(mlp[2].weight).T, arr(mlp[2].bias), arr(mlp[4].weight).T, arr(mlp[4].bias)]


def save(path: str | Path, nets: Mapping[int, list[np.ndarray]], meta: Mapping[str, Any]
         ) -> Path:
    """Write the fitted networks (``{step: arrays}``) and ``meta`` (scalars or arrays) to
    ``path`` atomically."""
    from crane_env.io import atomic_path

    arrays: dict[str, np.ndarray] = {"steps": np.array(sorted(nets), dtype=np.int64)}
    for k, net in nets.items():
        for name, a in zip(_ARRAYS, net, strict=True):  # the weights in float32 (half the
            # file; the networks were fitted in float32), the input statistics in float64
            arrays[f"s{k}_{name}"] = np.asarray(a, dtype=np.float64 if name in ("mu", "sd")
                                                else np.float32)
    arrays.update({f"meta_{k}": np.asarray(v) for k, v in meta.items()})
    path = Path(path)
    with atomic_path(path) as tmp, open(tmp, "wb") as tmp_file:
        np.savez_compressed(tmp_file, **arrays)
    return path


__all__ = ["DEFAULT_PATH", "LiftoffLoadEstimator", "LoadFeatures", "LoadReader", "fit_step",
           "from_targets", "lift_traces", "load", "reflection", "save", "setting", "step_features",
           "targets"]
