"""Validation of training configs: every key checked, with the physics config's named errors
(``ConfigError("normalize.norm_obs", "expected true or false, got str 'no'")``).

A YAML file is plain data, so the types are strict: ``"no"`` is a string, not False, and a
learning rate written as ``"3e-4"`` is a string, not a number (the loader reads ``3e-4``
unquoted as a float).
"""

from __future__ import annotations

import math
import numbers
from collections.abc import Callable, Mapping
from typing import Any

from crane_env.errors import ConfigError


def _type_name(v: Any) -> str:
    return f"{type(v).__name__} {v!r}"


def boolean(key: str, v: Any) -> bool:
    if not isinstance(v, bool):
        raise ConfigError(key, f"expected true or false, got {_type_name(v)}")
    return v


def integer(lo: int | None = None, hi: int | None = None, also: tuple = ()) -> Callable:
    def check(key: str, v: Any) -> int:
        if v in also and not isinstance(v, bool):
            return v
        if isinstance(v, bool) or not isinstance(v, numbers.Integral):
            if isinstance(v, float) and v.is_integer():
                v = int(v)
            else:
                raise ConfigError(key, f"expected an integer{_range(lo, hi, also)}, got "
                                       f"{_type_name(v)}")
        v = int(v)
        if (lo is not None and v < lo) or (hi is not None and v > hi):
            raise ConfigError(key, f"{v} is outside the allowed range{_range(lo, hi, also)}")
        return v
    return check


def _range(lo, hi, also=(), lo_open=False, hi_open=False) -> str:
    if lo is None and hi is None:
        text = ""
    elif hi is None:
        text = f" {'>' if lo_open else '>='} {lo:g}"
    elif lo is None:
        text = f" {'<' if hi_open else '<='} {hi:g}"
    else:
        text = f" in {'(' if lo_open else '['}{lo:g}, {hi:g}{')' if hi_open else ']'}"
    if also:
        text += " or " + " or ".join(repr(a) for a in also)
    return text


def number(lo: float | None = None, hi: float | None = None, lo_open: bool = False,
           hi_open: bool = False, also: tuple = ()) -> Callable:
    def check(key: str, v: Any) -> float:
        if isinstance(v, str) and v in also:
            return v
        if v is None and None in also:
            return v
        if isinstance(v, bool) or not isinstance(v, numbers.Real):
            raise ConfigError(key, f"expected a number{_range(lo, hi, also, lo_open, hi_open)}, "
                                   f"got {_type_name(v)}")
        v = float(v)
        bad = (not math.isfinite(v) or (lo is not None and (v < lo or (lo_open and v == lo)))
               or (hi is not None and (v > hi or (hi_open and v == hi))))
        if bad:
            raise ConfigError(key, f"{v:g} is outside the allowed range"
                                   f"{_range(lo, hi, also, lo_open, hi_open)}")
        return v
    return check


def string(options: tuple[str, ...] | None = None) -> Callable:
    def check(key: str, v: Any) -> str:
        if not isinstance(v, str) or (options is not None and v not in options):
            allowed = f"one of {', '.join(options)}" if options else "a string"
            raise ConfigError(key, f"expected {allowed}, got {_type_name(v)}")
        return v
    return check


def optional(check: Callable) -> Callable:
    def inner(key: str, v: Any) -> Any:
        return None if v is None else check(key, v)
    return inner


def mapping(fields: Mapping[str, Callable] | None = None, values: Callable | None = None,
            open_keys: bool = False, unknown: str = "unknown key") -> Callable:
    """A mapping whose keys are ``fields`` (each validated by its check), or any string keys
    with values checked by ``values``; ``open_keys``: unknown keys pass unchecked."""
    def check(key: str, v: Any) -> dict:
        if not isinstance(v, Mapping):
            raise ConfigError(key, f"expected a mapping, got {_type_name(v)}")
        out = {}
        for k, x in v.items():
            sub = f"{key}.{k}" if key else str(k)
            if fields is not None and k in fields:
                out[k] = fields[k](sub, x)
            elif values is not None:
                out[k] = values(sub, x)
            elif open_keys:
                out[k] = x
            else:
                raise ConfigError(sub, f"{unknown}; allowed: {', '.join(fields or ())}")
        return out
    return check


def schedule_or(check_value: Callable) -> Callable:
    """A number (checked) or ``{schedule: linear, initial: X, final: Y}``."""
    sched = mapping({"schedule": string(("linear",)), "initial": check_value,
                     "final": number(0.0)})

    def check(key: str, v: Any) -> Any:
        if isinstance(v, Mapping):
            out = sched(key, v)
            if "initial" not in out:
                raise ConfigError(f"{key}.initial", "a schedule needs its initial value")
            if out.get("schedule") != "linear":
                raise ConfigError(f"{key}.schedule", "a schedule must be {schedule: linear, "
                                                     "initial: X, final: Y}")
            return out
        return check_value(key, v)
    return check


def train_freq(key: str, v: Any) -> Any:
    if isinstance(v, list):
        if len(v) != 2 or v[1] not in ("step", "episode"):
            raise ConfigError(key, f"expected N or [N, step|episode], got {v!r}")
        return [integer(1)(f"{key}[0]", v[0]), v[1]]
    return integer(1)(key, v)


def net_arch(key: str, v: Any) -> Any:
    layers = _layers
    if isinstance(v, Mapping):
        return mapping({"pi": layers, "vf": layers, "qf": layers})(key, v)
    return layers(key, v)


def _layers(key: str, v: Any) -> list[int]:
    if not isinstance(v, list):
        raise ConfigError(key, f"expected a list of layer widths, got {_type_name(v)}")
    return [integer(1, 65536)(f"{key}[{i}]", x) for i, x in enumerate(v)]


def ent_coef(key: str, v: Any) -> Any:
    if isinstance(v, str):
        if v == "auto" or (v.startswith("auto_") and _is_float(v[5:]) and float(v[5:]) > 0):
            return v
        raise ConfigError(key, f"expected a number >= 0, 'auto' or 'auto_<initial>', got {v!r}")
    return number(0.0)(key, v)


def _is_float(text: str) -> bool:
    try:
        float(text)
        return True
    except ValueError:
        return False


#: the hyperparameters whose values are checked (any other argument of the algorithm's
#: constructor passes through to SB3 unchanged, which checks it itself)
HYPERPARAMS: dict[str, Callable] = {
    "learning_rate": schedule_or(number(0.0, 1.0, lo_open=True)),
    "gamma": number(0.0, 1.0, lo_open=True),
    "gae_lambda": number(0.0, 1.0),
    "n_steps": integer(1),
    "batch_size": integer(1),
    "n_epochs": integer(1),
    "clip_range": schedule_or(number(0.0, 1.0, lo_open=True)),
    "clip_range_vf": optional(number(0.0, lo_open=True)),
    "ent_coef": ent_coef,
    "vf_coef": number(0.0),
    "max_grad_norm": number(0.0, lo_open=True),
    "target_kl": optional(number(0.0, lo_open=True)),
    "normalize_advantage": boolean,
    "use_sde": boolean,
    "sde_sample_freq": integer(-1),
    "buffer_size": integer(1),
    "learning_starts": integer(0),
    "tau": number(0.0, 1.0, lo_open=True),
    "train_freq": train_freq,
    "gradient_steps": integer(-1),
    "policy_delay": integer(1),
    "target_policy_noise": number(0.0),
    "target_noise_clip": number(0.0),
    "target_update_interval": integer(1),
    "optimize_memory_usage": boolean,
    "stats_window_size": integer(1),
    "action_noise": optional(mapping({"type": string(("normal", "ou")),
                                      "sigma": number(0.0)})),
    "policy_kwargs": optional(mapping({
        "net_arch": net_arch,
        "activation_fn": string(),  # the name is checked against ACTIVATIONS when built
        "log_std_init": number(-20.0, 5.0),
        "ortho_init": boolean,
        "squash_output": boolean,
        "n_critics": integer(1),
        "share_features_extractor": boolean,
        "use_expln": boolean,
        "full_std": boolean,
    }, open_keys=True)),
}

ENV: dict[str, Callable] = {
    "id": string(("CraneLift-v0", "CraneLift-v1")),
    "reward_preset": string(("friction", "smooth")),
    "observe_ship": string(("full", "position", "none")),
    "action_mode": string(("level", "ramp")),
    "interpolate": boolean,
    "ramp_rate": number(0.0, lo_open=True),
    "num_envs": integer(1, 4096),
    "config": string(),
    "fidelity": string(),
    "control_period": number(0.0, 10.0, lo_open=True),
    "substeps": integer(1),
    "time_limit": number(0.0, lo_open=True),
    "max_episode_steps": integer(1),
    "reward_weights": mapping(values=number()),
    "rated_load": number(0.0, lo_open=True),
    "overload_factor": number(1.0, lo_open=True),
    "max_contact_force": number(0.0, lo_open=True),
    "clear_margin": number(0.0),
    "parallel": lambda key, v: v if isinstance(v, (bool, str)) or v is None
    else integer(1)(key, v),
    "distribution": optional(mapping(open_keys=True, values=None)),
}

#: the top level of a training config: each section and its check
SCHEMA: dict[str, Callable] = {
    "algo": optional(string()),
    "policy": string(("MlpPolicy", "MlpLstmPolicy")),
    "total_timesteps": integer(1),
    "torch_threads": integer(1, 256),
    "env": mapping(ENV, unknown="unknown env argument"),
    "normalize": mapping({"norm_obs": boolean, "norm_reward": boolean,
                          "clip_obs": number(0.0, lo_open=True),
                          "clip_reward": number(0.0, lo_open=True)}),
    "eval": mapping({"num_scenarios": integer(1, 4096), "seed": integer(0),
                     "freq": integer(1)}),
    "checkpoint": mapping({"freq": integer(1), "save_replay_buffer": boolean}),
    "hyperparams": mapping(HYPERPARAMS, open_keys=True),
    "initial_action": optional(number(-1.0, 1.0, lo_open=True, hi_open=True)),
    "prefill": optional(mapping({"steps": integer(1), "action": number(-1.0, 1.0),
                                 "sigma": number(0.0)})),
    "residual": optional(mapping({"baseline": string(), "scale": number(0.0, lo_open=True),
                                  "family": optional(string()),
                                  "params": optional(mapping(values=number())),
                                  "student_sha256": optional(string())})),
    "frame_stack": optional(integer(1)),
    "load_estimate": optional(string()),
    "load_estimate_symmetric": boolean,
    "tensorboard": boolean,
    "progress_bar": boolean,
}


def validate(cfg: Mapping[str, Any], where: str = "") -> dict:
    """Check every key of a (merged) training config; returns it with integral floats made
    ints. ``where`` (a file) is added to the messages."""
    try:
        return mapping(SCHEMA)("", cfg)
    except ConfigError as exc:
        if not where:
            raise
        raise ConfigError(exc.key, f"{exc.args[0].split(': ', 1)[1]} (in {where})") from None


__all__ = ["ENV", "HYPERPARAMS", "SCHEMA", "validate"]
