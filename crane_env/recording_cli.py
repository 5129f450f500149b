"""Plugin module for crane_env.cli: the `record` and `view` subcommands."""

from crane_env.recording import add_parser  # noqa: F401
