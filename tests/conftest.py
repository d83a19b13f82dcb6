"""Shared fixtures: real Hopper-v5 environments and small advisors."""

from __future__ import annotations

import itertools
import os

os.environ.setdefault("MUJOCO_GL", "egl")  # never open a window in tests

import gymnasium as gym
import numpy as np
import pytest

from advice_gym import CallableAdvisor, MLPAdvisor

HOPPER_OBS = 11
HOPPER_ACT = 3


def make_mlp(
    name: str,
    sizes: tuple[int, ...] = (HOPPER_OBS, 32, 32, HOPPER_ACT),
    seed: int = 0,
    **kwargs: object,
) -> MLPAdvisor:
    """A random-weight MLP advisor with the given layer sizes."""
    rng = np.random.default_rng(seed)
    weights = [rng.normal(0, 1 / np.sqrt(a), (a, b)) for a, b in itertools.pairwise(sizes)]
    biases = [rng.normal(0, 0.1, b) for b in sizes[1:]]
    return MLPAdvisor(weights, biases, name=name, **kwargs)  # type: ignore[arg-type]


def constant(name: str, value: float, dim: int = HOPPER_ACT) -> CallableAdvisor:
    """An advisor that always proposes ``value`` in every dimension."""
    return CallableAdvisor(lambda obs: np.full((len(obs), dim), value), name=name)


@pytest.fixture
def hopper() -> gym.Env:
    env = gym.make("Hopper-v5")
    yield env
    env.close()
