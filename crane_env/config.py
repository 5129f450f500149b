"""Loading parameter profiles from plain YAML files."""

from __future__ import annotations

import re
from pathlib import Path

import yaml

from crane_env.errors import ConfigError
from crane_env.params import CraneConfig, config_from_dict, to_dict

#: the shipped profiles, package data (the repository's top-level ``configs`` links here)
CONFIG_DIR = Path(__file__).resolve().parent / "configs"
PROFILES = ("paper", "sts")


class _Loader(yaml.SafeLoader):
    """Safe loader that reads ``1e5`` and ``5.0e5`` as floats (YAML 1.2), not as strings."""


_Loader.add_implicit_resolver(
    "tag:yaml.org,2002:float",
    re.compile(r"""^(?:[-+]?(?:[0-9][0-9_]*)\.[0-9_]*(?:[eE][-+]?[0-9]+)?
                    |[-+]?(?:[0-9][0-9_]*)(?:[eE][-+]?[0-9]+)
                    |\.[0-9_]+(?:[eE][-+]?[0-9]+)?
                    |[-+]?\.(?:inf|Inf|INF)
                    |\.(?:nan|NaN|NAN))$""", re.X),
    list("-+0123456789."),
)


def load_config(name_or_path: str | Path | CraneConfig = "paper") -> CraneConfig:
    """Load a validated :class:`CraneConfig`.

    Parameters
    ----------
    name_or_path : str or Path or CraneConfig
        ``"paper"`` (the seed's reference crane, design.md section 3), ``"sts"`` (a modern
        ship-to-shore crane with a 10 t spreader) or the path of a YAML file. A config is
        returned as it is.

    Raises
    ------
    ConfigError
        Unknown profile, unreadable or unparsable file (with its path and line), unknown key,
        wrong type or a value outside its physical range (with key, unit and allowed range).
    """
    if isinstance(name_or_path, CraneConfig):
        return name_or_path
    text = str(name_or_path)
    if text in PROFILES:
        path = CONFIG_DIR / f"{text}.yaml"
    else:
        path = Path(text)
        if path.suffix not in (".yaml", ".yml"):
            raise ConfigError("config", f"{text!r} is neither a profile ({', '.join(PROFILES)}) "
                                        "nor a .yaml/.yml file")
    try:
        raw = path.read_text()
    except OSError as exc:
        raise ConfigError("config", f"cannot read {path}: {exc.strerror}") from None
    try:
        data = yaml.load(raw, Loader=_Loader)  # noqa: S506 (a SafeLoader)
    except yaml.YAMLError as exc:
        mark = getattr(exc, "problem_mark", None)
        where = f"{path}, line {mark.line + 1}" if mark is not None else str(path)
        raise ConfigError("config", f"cannot parse {where}: "
                                    f"{getattr(exc, 'problem', None) or exc}") from None
    if data is None:
        data = {}
    try:
        cfg = config_from_dict(data)
        if cfg.numerics.dt > 0.0:
            from crane_env.numerics import check_dt  # the kernel is needed only here

            check_dt(cfg, cfg.numerics.dt)
        return cfg
    except ConfigError as exc:
        raise ConfigError(exc.key, f"{exc.args[0].split(': ', 1)[1]} (in {path})") from None


def dump_config(cfg: CraneConfig, path: str | Path) -> None:
    """Write a config as YAML (round-trips through :func:`load_config`)."""
    Path(path).write_text(yaml.safe_dump(to_dict(cfg), sort_keys=False))
