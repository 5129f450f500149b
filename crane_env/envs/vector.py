"""A natively batched Gymnasium ``VectorEnv`` of ``CraneLift-v0``.

All sub-environments are rows of one :class:`~crane_env.envs.lift.LiftTask` and advance in one
call of the numba kernel per step (``batch_advance``; ``batch_advance_parallel`` from 4 envs on).
Sub-environment ``i`` behaves exactly like a :class:`~crane_env.envs.lift.CraneLiftEnv` that
was reset with ``seed + i`` and wrapped in ``TimeLimit(max_episode_steps)``.

Autoreset (``autoreset_mode=``, the attribute ``autoreset_mode`` and
``metadata["autoreset_mode"]``, as Gymnasium's sync and async vector envs):

* :attr:`~gymnasium.vector.AutoresetMode.NEXT_STEP` (default, Gymnasium's): the step on
  which a sub-environment terminates or truncates returns its final observation and info; the
  next :meth:`step` ignores its action, resets it (drawing the next scenario from its own
  generator) and returns the first observation of the new episode with reward 0,
  ``terminated=False`` and ``truncated=False``;
* :attr:`~gymnasium.vector.AutoresetMode.SAME_STEP`: that step resets it at once and returns
  the new episode's first observation and reset info, with the final observation in
  ``infos["final_obs"]`` (an object array, None for the others) and the final info in
  ``infos["final_info"]`` (the info dict, masked to the finished sub-environments), each with
  its mask ``"_final_obs"``, ``"_final_info"``;
* :attr:`~gymnasium.vector.AutoresetMode.DISABLED`: no autoreset; reset finished
  sub-environments with ``reset(options={"reset_mask": ...})`` before stepping them again.

``infos`` is a dict of numeric arrays with the keys of :data:`~crane_env.envs.lift.INFO_KEYS`
(``(num_envs,)``; the scenario's vector fields ``(num_envs, 3)``, e.g.
``infos["scenario_com_offset"]``) and, for each, a boolean mask ``"_<key>"``: the layout
``SyncVectorEnv`` and ``AsyncVectorEnv`` give, value for value.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

import numpy as np
from gymnasium import spaces
from gymnasium.utils import seeding
from gymnasium.vector import AutoresetMode, VectorEnv
from gymnasium.vector.utils import batch_space

from crane_env.envs import DEFAULT_MAX_EPISODE_STEPS
from crane_env.envs.distribution import ScenarioDistribution
from crane_env.envs.lift import (
    LiftTask,
    as_actions,
    as_scenario,
    check_options,
    env_control_period,
    resolve_config,
)
from crane_env.envs.viewing import RENDER_MODES, RenderMixin, check_render_mode, render_metadata
from crane_env.params import CraneConfig
from crane_env.scenario import Scenario


def as_autoreset_mode(mode: Any) -> AutoresetMode:
    """An :class:`~gymnasium.vector.AutoresetMode` from itself or its value (``"SameStep"``,
    ...); ``ValueError`` listing the modes."""
    if isinstance(mode, AutoresetMode):
        return mode
    for m in AutoresetMode:
        if isinstance(mode, str) and mode.lower() in (m.value.lower(), m.name.lower()):
            return m
    raise ValueError(f"autoreset_mode {mode!r} is not supported; modes: "
                     + ", ".join(f"AutoresetMode.{m.name}" for m in AutoresetMode))


def with_masks(cols: Mapping[str, Any], n: int, mask: np.ndarray | None = None) -> dict:
    """The info dict of a vector env from columns (arrays with the batch first, dicts of
    them): each key with its boolean mask ``"_<key>"``, as ``VectorEnv._add_info`` builds it.
    ``mask``: only these rows report (the others' values are zeroed, as Gymnasium leaves
    them)."""
    out: dict[str, Any] = {}
    for k, v in cols.items():
        if isinstance(v, Mapping):
            out[k] = with_masks(v, n, mask)
        elif mask is None:
            out[k] = v
        else:
            v = v.copy()
            v[~mask] = 0
            out[k] = v
        out[f"_{k}"] = np.ones(n, dtype=bool) if mask is None else mask.copy()
    return out


def _per_env_scenarios(value: Any, n: int) -> list[Scenario | None]:
    """``options["scenario"]``: one scenario for all envs, or a sequence of ``n`` (None: draw)."""
    if value is None:
        return [None] * n
    if isinstance(value, (Scenario, Mapping)):
        sc = as_scenario(value)
        return [sc] * n
    if isinstance(value, Sequence) and not isinstance(value, (str, bytes)):
        if len(value) != n:
            raise ValueError(f"options['scenario'] has {len(value)} entries; expected one per "
                             f"env ({n}) or a single Scenario")
        return [None if v is None else as_scenario(v) for v in value]
    raise ValueError("options['scenario'] must be a Scenario, a dict or a sequence of them, got "
                     f"{type(value).__name__}")


class CraneLiftVectorEnv(RenderMixin, VectorEnv):
    """``num_envs`` lifts stepped together (see the module docstring and
    :class:`~crane_env.envs.lift.CraneLiftEnv` for spaces, reward and episode end).

    Parameters
    ----------
    num_envs : int
        Number of sub-environments.
    max_episode_steps : int or None
        Truncation after this many steps of a sub-environment's episode (``gymnasium.make_vec``
        passes the registered 400); None or <= 0: no truncation.
    parallel : bool or None
        Use the multi-threaded kernel; None: from :data:`~crane_env.envs.lift.PARALLEL_THRESHOLD` (4) envs on.
    time_limit : float or None
        Divisor of the ``time_fraction`` observation (s); None:
        ``max_episode_steps * control_period`` (40 s by default).
    autoreset_mode : AutoresetMode or str
        ``NEXT_STEP`` (default), ``SAME_STEP`` or ``DISABLED`` (module docstring).
    render_mode : str or None
        ``"rgb_array"``: :meth:`render` returns one frame per sub-environment (a list);
        ``"human"``: sub-environment 0 shown live (:mod:`crane_env.envs.viewing`).
    **kwargs
        The other arguments of :class:`~crane_env.envs.lift.CraneLiftEnv` (``config``,
        ``fidelity``, ``control_period``, ``substeps``, ``distribution``, ``reward_weights``,
        ``rated_load``, ``overload_factor``, ``max_contact_force``, ``clear_margin``).

    ``reset(seed=s)`` seeds sub-environment ``i``'s generator with ``s + i`` (``seed`` may also be
    a list of ``num_envs`` seeds). ``options``: ``"scenario"`` (one Scenario/dict for all, or a
    sequence of ``num_envs``, None entries drawn), ``"config"`` (the parameter set from now on)
    and ``"reset_mask"`` (boolean ``(num_envs,)``: reset only these sub-environments).
    """

    metadata = {"autoreset_mode": AutoresetMode.NEXT_STEP, "render_modes": list(RENDER_MODES),
                "render_fps": 10}
    #: the batched task (``CraneLift-v1``: :class:`~crane_env.envs.lift_v1.LiftTaskV1`)
    task_class: type = LiftTask

    def __init__(self, num_envs: int = 1, *,
                 max_episode_steps: int | None = DEFAULT_MAX_EPISODE_STEPS,
                 parallel: bool | None = None, render_mode: str | None = None,
                 autoreset_mode: AutoresetMode | str = AutoresetMode.NEXT_STEP,
                 config: CraneConfig | str | Path | None = None, fidelity: str | None = None,
                 control_period: float | None = None, substeps: int | None = None,
                 time_limit: float | None = None,
                 distribution: ScenarioDistribution | None = None,
                 reward_weights: Mapping[str, float] | None = None,
                 rated_load: float = 40000.0, overload_factor: float = 2.5,
                 max_contact_force: float = 1.0e6, clear_margin: float = 0.1,
                 **task_kwargs: Any):
        self.render_mode = check_render_mode(render_mode, self.metadata["render_modes"])
        self.autoreset_mode = as_autoreset_mode(autoreset_mode)
        if max_episode_steps is not None and max_episode_steps <= 0:
            max_episode_steps = None
        self.max_episode_steps = max_episode_steps
        config = resolve_config(config, fidelity)  # parsed once, for the period and the task
        control_period = env_control_period(config, control_period)
        if time_limit is None and max_episode_steps is not None:
            time_limit = max_episode_steps * control_period
        self.task = self.task_class(num_envs, config=config, fidelity=fidelity,
                             control_period=control_period, substeps=substeps,
                             time_limit=time_limit, distribution=distribution,
                             reward_weights=reward_weights, rated_load=rated_load,
                             overload_factor=overload_factor,
                             max_contact_force=max_contact_force, clear_margin=clear_margin,
                             parallel=parallel, **task_kwargs)
        self.num_envs = self.task.n
        self.metadata = {**render_metadata(self.metadata, self.task.control_period),
                         "autoreset_mode": self.autoreset_mode}
        self.single_observation_space = spaces.Box(self.task.obs_low.copy(),
                                                   self.task.obs_high.copy(), dtype=np.float32)
        self.single_action_space = spaces.Box(-1.0, 1.0, shape=(1,), dtype=np.float32)
        self.observation_space = batch_space(self.single_observation_space, self.num_envs)
        self.action_space = batch_space(self.single_action_space, self.num_envs)
        self.rngs: list[np.random.Generator] | None = None
        self._autoreset = np.zeros(self.num_envs, dtype=bool)
        self._started = False
        self._action_shapes = ((self.num_envs, 1), (self.num_envs,))

    # ---------------------------------------------------------------- reset
    def reset(self, *, seed: int | Sequence[int] | None = None, options: dict | None = None):
        n = self.num_envs
        opts = check_options(options, extra=("reset_mask",))
        mask = opts.get("reset_mask")
        if mask is None:
            rows = np.arange(n)
        else:
            mask = np.asarray(mask)
            if mask.shape != (n,) or mask.dtype != np.bool_:
                raise ValueError(f"options['reset_mask'] must be a boolean array of shape ({n},),"
                                 f" got {mask!r}")
            if not self._started and not mask.all():
                raise ValueError("the first reset must reset every sub-environment")
            rows = np.flatnonzero(mask)
        if seed is None:
            seeds: list[int | None] = [None] * n
        elif isinstance(seed, (int, np.integer)) and not isinstance(seed, (bool, np.bool_)):
            if seed < 0:
                raise ValueError(f"seed must be an integer >= 0, got {seed!r}")
            super().reset(seed=int(seed))
            seeds = [int(seed) + i for i in range(n)]
        elif isinstance(seed, (Sequence, np.ndarray)) and not isinstance(seed, (str, bytes)):
            seeds = list(seed)
            if len(seeds) != n:
                raise ValueError(f"seed has {len(seeds)} entries; expected {n} or one int")
            for s_ in seeds:
                if s_ is not None and not (isinstance(s_, (int, np.integer))
                                           and not isinstance(s_, (bool, np.bool_))
                                           and s_ >= 0):
                    raise ValueError(f"seed entries must be integers >= 0 or None, got {s_!r} "
                                     f"in {seed!r}")
        else:
            raise ValueError(f"seed must be None, an integer >= 0 or a sequence of {n} of them, "
                             f"got {type(seed).__name__} {seed!r}")
        if self.rngs is None:
            self.rngs = [seeding.np_random(s)[0] for s in seeds]
        else:
            for i in rows:
                if seeds[i] is not None:
                    self.rngs[i] = seeding.np_random(seeds[i])[0]
        if "config" in opts:
            if mask is not None and not mask.all():
                raise ValueError("options['config'] needs a reset of every sub-environment")
            self.task.set_config(opts["config"])
        given = _per_env_scenarios(opts.get("scenario"), n)
        self._reset_rows(rows, given)
        self._autoreset[rows] = False
        self._started = True
        if self.render_mode == "human":
            self._show_human()
        return self.task.obs.copy(), self._infos()

    def _reset_rows(self, rows: np.ndarray, given: list[Scenario | None] | None = None) -> None:
        scenarios = []
        for i in rows:
            sc = None if given is None else given[i]
            scenarios.append(self.task.distribution.sample(self.rngs[i]) if sc is None else sc)
        self.task.reset(rows, scenarios)

    # ---------------------------------------------------------------- step
    def step(self, actions):
        if not self._started:
            raise RuntimeError("call reset() before step()")
        task = self.task
        a = as_actions(actions, self.num_envs, self._action_shapes)
        mode = self.autoreset_mode
        ar = self._autoreset
        if mode is AutoresetMode.DISABLED and ar.any():
            raise RuntimeError(f"sub-environments {np.flatnonzero(ar).tolist()} have finished "
                               "their episode (autoreset_mode=DISABLED): reset them first, "
                               "reset(options={'reset_mask': mask})")
        clipped = np.clip(a, -1.0, 1.0)
        task.action_clipped += clipped != a
        terminated = task.step(clipped)
        if self.max_episode_steps is not None:
            truncated = task.steps >= self.max_episode_steps
        else:
            truncated = np.zeros(self.num_envs, dtype=bool)
        if mode is AutoresetMode.NEXT_STEP and ar.any():
            # these finished on the previous step; start their next episode
            rows = np.flatnonzero(ar)
            self._reset_rows(rows)
            terminated[rows] = False
            truncated[rows] = False
        done = terminated | truncated
        self._autoreset = done
        rewards = task.reward.copy()
        final = None
        if mode is AutoresetMode.SAME_STEP and done.any():
            final_obs = np.full(self.num_envs, None, dtype=object)
            rows = np.flatnonzero(done)
            for i in rows:
                final_obs[i] = task.obs[i].copy()
            final = {"final_obs": final_obs, "_final_obs": done.copy(),
                     "final_info": self._infos(done), "_final_info": done.copy()}
            self._reset_rows(rows)
            self._autoreset = np.zeros(self.num_envs, dtype=bool)
        infos = self._infos()
        if final is not None:
            infos = {**final, **infos}
        if self.render_mode == "human":
            self._show_human()
        return (task.obs.copy(), rewards, terminated, truncated, infos)

    def _infos(self, mask: np.ndarray | None = None) -> dict[str, Any]:
        return with_masks(self.task.info_columns(), self.num_envs, mask)

    # ---------------------------------------------------------------- misc
    @property
    def scenarios(self) -> list[Scenario | None]:
        """The current scenario of each sub-environment."""
        return list(self.task.scenarios)

    def render(self):
        """``"rgb_array"``: a list of one frame per sub-environment; else None."""
        if self.render_mode == "rgb_array":
            return self._frames(range(self.num_envs))
        return None

    def close_extras(self, **kwargs):
        self._close_view()


class CraneLiftV1VectorEnv(CraneLiftVectorEnv):
    """``CraneLift-v1`` natively batched (``gymnasium.make_vec("CraneLift-v1", n)``): as
    :class:`CraneLiftVectorEnv` over :class:`~crane_env.envs.lift_v1.LiftTaskV1`; the extra
    arguments of :class:`~crane_env.envs.lift_v1.CraneLiftV1Env` (``reward_preset``,
    ``observe_ship``, ``action_mode``, ...) pass through."""

    @property
    def task_class(self):  # imported late: v0 users never load the v1 kernel
        from crane_env.envs.lift_v1 import LiftTaskV1

        return LiftTaskV1

    def __init__(self, num_envs: int = 1, **kwargs: Any):
        super().__init__(num_envs, **kwargs)
        from crane_env.envs.spec import observation_structure

        self.observation_structure = observation_structure()

    def observation_spec(self, i: int = 0):
        """Indices and divisors of sub-environment ``i``'s observation."""
        return self.task.observation_spec(i)


__all__ = ["CraneLiftV1VectorEnv", "CraneLiftVectorEnv"]
