"""Test-wide settings that must be in place before MuJoCo is first imported."""

import os

# Headless rendering (software EGL); the README's test command sets it too.
os.environ.setdefault("MUJOCO_GL", "egl")


import pytest  # noqa: E402
from predictor_fixtures import tiny_predictor  # noqa: E402


@pytest.fixture(scope="session")
def random_net(tmp_path_factory):
    """A tiny untrained averta17 predictor checkpoint (random weights, seed 0)."""
    return tiny_predictor(tmp_path_factory.mktemp("random") / "net")


@pytest.fixture(scope="session")
def slip_net(tmp_path_factory):
    """A tiny averta17 predictor checkpoint that always decides a slip."""
    return tiny_predictor(tmp_path_factory.mktemp("slip") / "net", slip=True)
