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


#: the DeprecationWarning Gymnasium gives ``make("CraneLift-v0")`` now that v1 is registered
V0_OUT_OF_DATE = r".*CraneLift-v0 is out of date"
