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
    """Safe loader that reads ``1e5`` and ``5.0e5`` as floats (YAML 1.2), not as strings, and
    refuses a key given twice in one mapping (PyYAML would keep the last silently). Merge keys
    (``<<: *anchor``) work: the mapping's own keys override the merged ones."""

    def construct_mapping(self, node, deep=False):
        if isinstance(node, yaml.MappingNode):
            seen: dict = {}
            for key_node, _ in node.value:
                if key_node.tag == "tag:yaml.org,2002:merge":
                    continue  # flattened by the base class
                key = self.construct_object(key_node, deep=True)
                try:
                    first = seen.get(key)
                except TypeError:  # an unhashable key: the base class reports it
                    continue
                if first is not None:
                    raise yaml.constructor.ConstructorError(
                        None, None, f"duplicate key {key!r} (first given on line {first}): "
                        "each key may appear once", key_node.start_mark)
                seen[key] = key_node.start_mark.line + 1
        return super().construct_mapping(node, deep=deep)


_Loader.add_implicit_resolver(
    "tag:yaml.org,2002:float",
    re.compile(r"""^(?:[-+]?(?:[0-9][0-9_]*)\.[0-9_]*(?:[eE][-+]?[0-9]+)?
                    |[-+]?(?:[0-9][0-9_]*)(?:[eE][-+]?[0-9]+)
                    |\.[0-9_]+(?:[eE][-+]?[0-9]+)?
                    |[-+]?\.(?:inf|Inf|INF)
                    |\.(?:nan|NaN|NAN))$""", re.X),
    list("-+0123456789."),
)


def load_yaml(path: str | Path, key: str = "config") -> object:
    """Parse a YAML file with the toolkit's loader (YAML 1.2 floats, duplicate keys refused).

    Raises :class:`~crane_env.ConfigError` (named ``key``) for an unreadable file or a parse
    error, with the path and the line.
    """
    path = Path(path)
    try:
        raw = path.read_text(encoding="utf-8")
    except (OSError, UnicodeDecodeError) as exc:
        raise ConfigError(key, f"cannot read {path}: "
                               f"{getattr(exc, 'strerror', None) or exc}") from None
    return parse_yaml(raw, path, key)


def parse_yaml(text: str, source: str | Path = "<string>", key: str = "config") -> object:
    """Parse YAML text (see :func:`load_yaml`); ``source`` names it in errors."""
    try:
        return yaml.load(text, Loader=_Loader)  # noqa: S506 (a SafeLoader)
    except yaml.YAMLError as exc:
        mark = getattr(exc, "problem_mark", None)
        where = f"{source}, line {mark.line + 1}" if mark is not None else str(source)
        raise ConfigError(key, f"cannot parse {where}: "
                               f"{getattr(exc, 'problem', None) or exc}") from None


def load_config(name_or_path: str | Path | CraneConfig = "paper") -> CraneConfig:
    """Load a validated :class:`CraneConfig`.

    Parameters
    ----------
    name_or_path : str or Path or CraneConfig
        ``"paper"`` (the paper's reference crane, docs/design.md, "Parameters"), ``"sts"`` (a modern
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
    data = load_yaml(path)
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
    """Write a config as YAML (round-trips through :func:`load_config`), atomically."""
    from crane_env.io import atomic_write_text

    atomic_write_text(path, yaml.safe_dump(to_dict(cfg), sort_keys=False))
