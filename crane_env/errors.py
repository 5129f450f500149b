"""The one error type for invalid configuration, scenarios and inputs."""

from __future__ import annotations


class ConfigError(ValueError):
    """A configuration value, scenario field or input is invalid.

    The message always names the offending key, its unit and what is allowed, so that a user
    can fix the file or the call without reading the source.

    Attributes
    ----------
    key : str
        Dotted name of the offending field (``"rope.youngs_modulus"``, ``"scenario.gap_x"``).
    """

    def __init__(self, key: str, message: str):
        self.key = key
        super().__init__(f"{key}: {message}")
