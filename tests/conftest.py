"""Shared fixtures: the paper profile and its fast variant."""

import pytest

import crane_env


@pytest.fixture(scope="session")
def paper():
    return crane_env.load_config("paper")


@pytest.fixture(scope="session")
def fast(paper):
    """Massless sheaves, rigid drum support: docs/design.md, "Fidelities"."""
    return paper.replace(model={"sheaves": "massless", "drum_support": "rigid"})
