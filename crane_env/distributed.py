"""Scale-out on Ray: the cluster, the workers' environment, the warm-up and ordered gathers.

Everything that runs the toolkit's jobs on Ray goes through this module: ``crane-env evaluate
--ray``, ``crane-env tune --ray``, ``crane-env plan --ray`` (the oracle planner) and
``crane-env sweep`` (Ray Tune over SB3 training runs). Ray is imported lazily, so the package
works without it; a ``--ray`` command without Ray installed stops with exit code 2 and the
install hint :data:`INSTALL_HINT`.

* :func:`connect` joins the cluster at ``address`` (or ``RAY_ADDRESS``), or starts a local one
  with a capped object store (:data:`LOCAL_OBJECT_STORE`); a Ray session already started in
  this process (a test's) is used as it is and left running.
* :func:`runtime_env`: every task runs with ``NUMBA_NUM_THREADS=1`` (and one BLAS / OpenMP /
  torch thread), one task per CPU, and with ``NUMBA_CACHE_DIR`` when one is given (else the
  kernel's own per-user cache, ``~/.cache/crane_env/numba``, on each node).
* :func:`warm_up` runs one task on every node that compiles the kernels into that node's numba
  cache (or loads them from it), before the work is spread, so that the workers of a node do
  not all compile at once (20-60 s each, cold).
* :func:`ordered_map` submits one task per item and returns the results in submission order,
  so a distributed job writes the same files, byte for byte, as the local one.
"""

from __future__ import annotations

import contextlib
import os
import time
from collections.abc import Callable, Iterator, Sequence
from dataclasses import dataclass, field
from typing import Any

from crane_env.errors import ConfigError

INSTALL_HINT = "pip install 'crane_env[dist]' (Ray Core and Tune: ray[tune]==2.61.0, optuna)"
#: object store of a local cluster started here (bytes); Ray reserves ~30 % of RAM otherwise
LOCAL_OBJECT_STORE = 512 * 2 ** 20
#: the environment of every task (one thread each: Ray gives each task one CPU)
THREAD_VARS = {"NUMBA_NUM_THREADS": "1", "OMP_NUM_THREADS": "1", "MKL_NUM_THREADS": "1",
               "OPENBLAS_NUM_THREADS": "1"}


def ray_available() -> bool:
    import importlib.util

    return importlib.util.find_spec("ray") is not None


def require_ray(flag: str = "--ray"):
    """The ``ray`` module, or a :class:`~crane_env.ConfigError` naming ``flag`` and the install
    hint (the command line turns it into exit code 2)."""
    try:
        import ray
    except ImportError:
        raise ConfigError(flag, f"Ray is not installed; install it with: {INSTALL_HINT}") \
            from None
    return ray


def runtime_env(numba_cache_dir: str | os.PathLike | None = None) -> dict[str, Any]:
    """The ``runtime_env`` of every task: :data:`THREAD_VARS` and, with ``numba_cache_dir``
    (default: this process's ``NUMBA_CACHE_DIR``, if set), ``NUMBA_CACHE_DIR``. The path is
    used as it is on every node, so it should be node-local (``/tmp/...``, a local disk)."""
    env = dict(THREAD_VARS)
    cache = numba_cache_dir if numba_cache_dir is not None else os.environ.get("NUMBA_CACHE_DIR")
    if cache:
        env["NUMBA_CACHE_DIR"] = str(cache)
    return {"env_vars": env}


@dataclass
class Cluster:
    """A connected Ray session: ``address`` (None: a local cluster started here), the
    ``runtime_env`` of the tasks, the cluster's CPUs and nodes, and the warm-up's report."""

    address: str | None
    runtime_env: dict[str, Any]
    started_here: bool
    cpus: int = 0
    nodes: int = 0
    warm_up: list[dict] = field(default_factory=list)

    def remote(self, fn: Callable, **options):
        """``fn`` as a Ray task with one CPU and the cluster's runtime environment."""
        import ray

        opts = {"num_cpus": 1, "runtime_env": self.runtime_env, **options}
        return ray.remote(fn).options(**opts)


def connect(address: str | None = None, *, num_cpus: int | None = None,
            numba_cache_dir: str | os.PathLike | None = None, warm: bool = True,
            log: Callable[[str], None] | None = print) -> Cluster:
    """Join or start a Ray cluster (see the module docstring); with ``warm``, run
    :func:`warm_up`. ``address``: ``"auto"``, ``"HOST:6379"`` or ``"ray://HOST:10001"``;
    default ``RAY_ADDRESS``; neither: a local cluster of ``num_cpus`` (default: all)."""
    ray = require_ray()
    if num_cpus is not None and num_cpus < 1:
        raise ConfigError("--num-cpus", f"{num_cpus}: at least 1 CPU is required")
    env = runtime_env(numba_cache_dir)
    address = address or os.environ.get("RAY_ADDRESS") or None
    started = False
    if address and not ray.is_initialized():
        _check_reachable(address)  # ray.init would retry for minutes
    if ray.is_initialized():
        pass  # a session of this process (a test's, or a caller's): use it, leave it running
    else:
        import logging

        kw: dict[str, Any] = {"runtime_env": env, "logging_level": logging.WARNING,
                              "log_to_driver": True}
        try:
            if address:
                ray.init(address=address, **kw)
            else:
                ray.init(num_cpus=num_cpus, include_dashboard=False,
                         object_store_memory=LOCAL_OBJECT_STORE, **kw)
        except ConnectionError as exc:
            raise ConfigError("--address", f"cannot connect to the Ray cluster at {address!r}: "
                                           f"{exc}") from None
        started = True
    cluster = Cluster(address=address, runtime_env=env, started_here=started)
    res = ray.cluster_resources()
    cluster.cpus = int(res.get("CPU", 0))
    cluster.nodes = len(_cpu_nodes())
    if log:
        where = address or ("the running Ray session" if not started else "a local cluster")
        log(f"ray: {where}, {cluster.nodes} node(s), {cluster.cpus} CPUs")
    if warm:
        warm_up(cluster, log=log)
    return cluster


def _check_reachable(address: str) -> None:
    """A ``HOST:PORT`` address answers a TCP connection within 5 s (``auto`` and ``ray://``
    addresses are left to Ray); else a ConfigError naming ``--address``."""
    import socket

    if address == "auto" or "://" in address:
        return
    host, _, port = address.rpartition(":")
    if not host or not port.isdigit():
        raise ConfigError("--address", f"{address!r}: expected HOST:PORT (the head's GCS port, "
                                       "6379 by default), 'auto' or ray://HOST:PORT")
    try:
        socket.create_connection((host, int(port)), timeout=5.0).close()
    except OSError as exc:
        raise ConfigError("--address", f"nothing answers at {address} ({exc.strerror or exc}): "
                                       "is the head started (`ray start --head --port "
                                       f"{port}`)?") from None


@contextlib.contextmanager
def session(address: str | None = None, **kwargs) -> Iterator[Cluster]:
    """:func:`connect`, and at the end ``ray.shutdown()`` if the cluster was started here (a
    cluster joined at an address keeps running; only this driver disconnects)."""
    cluster = connect(address, **kwargs)
    try:
        yield cluster
    finally:
        if cluster.started_here:
            import ray

            ray.shutdown()


def _cpu_nodes() -> list[dict]:
    import ray

    return [n for n in ray.nodes() if n.get("Alive") and n.get("Resources", {}).get("CPU", 0) > 0]


def _kernel_dispatchers() -> list:
    """The numba task kernels every job runs (v0 and v1, serial and parallel)."""
    from crane_env.envs import task_kernel as tk0
    from crane_env.envs import task_kernel_v1 as tk1

    return [tk0.task_step, tk0.task_step_parallel, tk1.task_step, tk1.task_step_parallel]


def compile_kernels() -> dict[str, Any]:
    """Compile (or load from the numba cache) the kernels of the v0 and v1 envs, serial and
    parallel, with a two-step episode of each; returns where, how long, and the cache hits and
    misses of the task kernels in this process (misses: compiled here)."""
    import socket

    from baselines.evaluate import evaluate
    from crane_env.scenario import Scenario

    t0 = time.perf_counter()
    sc = [Scenario(cargo_mass=28000.0)] * 4
    for env_id in ("CraneLift-v0", "CraneLift-v1"):
        for n in (1, 4):  # the serial kernel, and the parallel one (from 4 envs on)
            evaluate("full_speed", sc[:n], env_id=env_id, progress=False,
                     env_kwargs={"max_episode_steps": 2})
    hits = misses = 0
    for d in _kernel_dispatchers():
        hits += sum(d.stats.cache_hits.values())
        misses += sum(d.stats.cache_misses.values())
    from crane_env import kernel

    return {"host": socket.gethostname(), "pid": os.getpid(),
            "seconds": round(time.perf_counter() - t0, 2), "cache_hits": hits,
            "cache_misses": misses, "cache_dir": str(kernel.CACHE_DIR),
            "numba_threads": _numba_threads()}


def _numba_threads() -> int:
    import numba

    return int(numba.get_num_threads())


def warm_up(cluster: Cluster, log: Callable[[str], None] | None = print) -> list[dict]:
    """One :func:`compile_kernels` task pinned to each node (all nodes at once); returns their
    reports (also kept in ``cluster.warm_up``). Cheap once a node's cache holds the kernels."""
    import ray
    from ray.util.scheduling_strategies import NodeAffinitySchedulingStrategy

    t0 = time.perf_counter()
    refs = [cluster.remote(compile_kernels, scheduling_strategy=NodeAffinitySchedulingStrategy(
        node_id=n["NodeID"], soft=False)).remote() for n in _cpu_nodes()]
    reports = _get(ray, refs)
    cluster.warm_up = reports
    if log:
        compiled = sum(1 for r in reports if r["cache_misses"])
        log(f"ray: warm-up on {len(reports)} node(s) in {time.perf_counter() - t0:.1f} s "
            f"({compiled} compiled, {len(reports) - compiled} loaded from the numba cache)")
    return reports


def _get(ray, refs: list, bar=None) -> list:
    """``ray.get(refs)`` in their order, updating ``bar`` as tasks finish; a task's exception
    is raised as itself (not wrapped in a ``RayTaskError``)."""
    try:
        if bar is not None:
            pending = list(refs)
            while pending:
                done, pending = ray.wait(pending, num_returns=1)
                bar.update(len(done))
        return ray.get(refs)
    except ray.exceptions.RayTaskError as exc:
        cause = getattr(exc, "cause", None)
        if isinstance(cause, Exception):
            raise cause from None
        raise


def ordered_map(cluster: Cluster, fn: Callable, items: Sequence[tuple], *,
                progress: bool = False, desc: str = "ray", unit: str = "task") -> list:
    """``[fn(*item) for item in items]``, one Ray task per item (one CPU each), gathered in
    submission order. ``fn`` must be importable by the workers (a module-level function)."""
    import ray

    task = cluster.remote(fn)
    refs = [task.remote(*item) for item in items]
    bar = None
    if progress:
        from tqdm.auto import tqdm

        bar = tqdm(total=len(refs), desc=desc, unit=unit, leave=False)
    try:
        return _get(ray, refs, bar)
    finally:
        if bar is not None:
            bar.close()


def add_ray_arguments(p, what: str = "the work") -> None:
    """``--ray``, ``--address``, ``--num-cpus`` and ``--numba-cache-dir`` on parser ``p``."""
    p.add_argument("--ray", action="store_true",
                   help=f"spread {what} over a Ray cluster (the output is the same, byte for "
                        "byte); needs the dist extra: " + INSTALL_HINT)
    p.add_argument("--address", default=None,
                   help="Ray cluster to join (default: RAY_ADDRESS; neither: a local cluster); "
                        "implies --ray")
    p.add_argument("--num-cpus", type=int, default=None,
                   help="CPUs of a local cluster (default: all of this machine's)")
    p.add_argument("--numba-cache-dir", default=None, metavar="DIR",
                   help="node-local numba cache of the workers (default: NUMBA_CACHE_DIR, else "
                        "~/.cache/crane_env/numba on each node)")


def wants_ray(args) -> bool:
    return bool(getattr(args, "ray", False) or getattr(args, "address", None))


def connect_from_args(args, log: Callable[[str], None] | None = print) -> Cluster:
    """:func:`connect` with the arguments of :func:`add_ray_arguments`."""
    return connect(args.address, num_cpus=args.num_cpus, numba_cache_dir=args.numba_cache_dir,
                   log=log)


def close(cluster: Cluster) -> None:
    """Shut Ray down if :func:`connect` started it."""
    if cluster.started_here:
        import ray

        ray.shutdown()


# ------------------------------------------------------------------ the jobs' tasks
def evaluate_chunk(name: str, options: dict, label: str, scenarios: list, seed: int,
                   start: int, env_id: str, env_kwargs: dict) -> list[dict]:
    """One Ray task of ``evaluate --ray``: ``name``'s episodes on ``scenarios``, the lifts
    ``start, start + 1, ...`` of the whole list (episode numbers and reset seeds as in the
    local run)."""
    from baselines.base import as_policy
    from baselines.evaluate import evaluate

    _one_thread()
    rows = evaluate(as_policy(name, **options), scenarios, seed=seed + start, progress=False,
                    name=label, env_id=env_id, env_kwargs=env_kwargs)
    for r in rows:
        r["episode"] += start
    return rows


def evaluate_ray(cluster: Cluster, policies: Sequence[tuple[str, dict, str]],
                 scenarios: Sequence, *, env_id: str = "CraneLift-v0",
                 env_kwargs: dict | None = None, seed: int = 0, chunk: int = 64,
                 progress: bool = True) -> list[dict]:
    """:func:`baselines.evaluate.evaluate` of each ``(name, options, label)`` policy over
    ``scenarios``, one task per policy and chunk of ``chunk`` lifts; the rows in the local
    order (policy by policy, lift by lift). ``name``: a baseline name or a path that every
    worker can read (a relative path is made absolute here)."""
    from pathlib import Path

    if not 1 <= chunk <= 64:
        raise ConfigError("--chunk", f"{chunk}: 1 to 64 lifts per task (the local batch is 64)")
    scenarios = list(scenarios)
    items = []
    for name, options, label in policies:
        path = Path(name)
        target = str(path.resolve()) if path.exists() else name
        for start in range(0, len(scenarios), chunk):
            items.append((target, dict(options), label, scenarios[start:start + chunk], seed,
                          start, env_id, dict(env_kwargs or {})))
    parts = ordered_map(cluster, evaluate_chunk, items, progress=progress, desc="evaluate",
                        unit="chunk")
    return [r for part in parts for r in part]


def candidate_objective(candidate: dict, scenarios: list, env_kwargs: dict | None) -> float:
    """One Ray task of ``tune --ray``: the training objective of one candidate."""
    from baselines.tuning import batch_objective

    _one_thread()
    return float(batch_objective([candidate], scenarios, env_kwargs=env_kwargs)[0])


def tune_objective(cluster: Cluster) -> Callable:
    """A drop-in for :func:`baselines.tuning.batch_objective` that evaluates each candidate
    of a generation as its own Ray task (the CMA-ES stays in the driver)."""
    import numpy as np

    def objective(candidates, scenarios, *, env_kwargs=None):
        scen = list(scenarios)
        vals = ordered_map(cluster, candidate_objective,
                           [(dict(c), scen, env_kwargs) for c in candidates])
        return np.array(vals, dtype=float)

    return objective


def candidate_objective_v1(family: str, candidate: dict, scenarios: list, t_full,
                           preset: str) -> float:
    """One Ray task of ``tune-v1 --ray``: the objective of one candidate of one family."""
    from baselines.tuning_v1 import batch_objective

    _one_thread()
    return float(batch_objective(family, [candidate], scenarios, t_full, preset)[0])


def tune_v1_objective(cluster: Cluster) -> Callable:
    """A drop-in for :func:`baselines.tuning_v1.batch_objective` that evaluates each candidate
    of a generation as its own Ray task (the CMA-ES stays in the driver)."""
    import numpy as np

    def objective(family, candidates, scenarios, t_full, preset):
        scen = list(scenarios)
        vals = ordered_map(cluster, candidate_objective_v1,
                           [(family, dict(c), scen, np.asarray(t_full), preset)
                            for c in candidates])
        return np.array(vals, dtype=float)

    return objective


def plan_one(scenario, planner, env_kwargs: dict | None, index: int, name: str) -> dict:
    """One Ray task of ``plan --ray``: the oracle planner on one lift (row ``index``)."""
    from baselines.planner import evaluate_planner

    _one_thread()
    row = evaluate_planner([scenario], planner, env_kwargs=env_kwargs, name=name)[0]
    row["episode"] = index
    return row


def plan_ray(cluster: Cluster, scenarios: Sequence, planner, *, env_kwargs=None,
             name: str = "planner_oracle", progress: bool = True) -> list[dict]:
    """:func:`baselines.planner.evaluate_planner`, one task per lift, rows in order."""
    items = [(sc, planner, env_kwargs, i, name) for i, sc in enumerate(scenarios)]
    return ordered_map(cluster, plan_one, items, progress=progress, desc="plan", unit="lift")


def _one_thread() -> None:
    """One numba and one torch thread in this task (its environment says so for a cluster
    started here; a joined session's workers may have been started otherwise)."""
    import numba

    numba.set_num_threads(1)
    with contextlib.suppress(ImportError):
        import sys

        if "torch" in sys.modules:
            sys.modules["torch"].set_num_threads(1)


__all__ = ["INSTALL_HINT", "LOCAL_OBJECT_STORE", "THREAD_VARS", "Cluster", "add_ray_arguments",
           "candidate_objective", "close", "compile_kernels", "connect", "connect_from_args",
           "evaluate_chunk", "evaluate_ray", "ordered_map", "plan_one", "plan_ray",
           "ray_available", "require_ray", "runtime_env", "session", "tune_objective",
           "candidate_objective_v1", "tune_v1_objective",
           "warm_up", "wants_ray"]
