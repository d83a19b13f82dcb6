"""Observation transforms and the action rescaling map."""

from __future__ import annotations

import numpy as np
import pytest
from gymnasium import spaces

from advice_gym import Compose, FlattenDict, Normalize
from advice_gym.advisors.transforms import action_rescaling


def test_normalize_matches_the_vecnormalize_formula():
    rng = np.random.default_rng(0)
    mean, var = rng.normal(size=5), rng.uniform(0.1, 3, size=5)
    obs = rng.normal(scale=30, size=(8, 5))
    expected = np.clip((obs - mean) / np.sqrt(var + 1e-8), -10, 10)
    np.testing.assert_allclose(Normalize(mean, var)(obs), expected, rtol=1e-5, atol=1e-5)
    assert np.abs(Normalize(mean, var, clip=None)(obs)).max() > 10


@pytest.mark.parametrize(
    ("kwargs", "message"),
    [
        ({"mean": [0.0, 1.0], "var": [1.0]}, "shape"),
        ({"mean": [0.0], "var": [-1.0]}, "non-negative"),
        ({"mean": [np.nan], "var": [1.0]}, "finite"),
        ({"mean": [0.0], "var": [1.0], "clip": 0.0}, "clip"),
    ],
)
def test_normalize_rejects_bad_statistics(kwargs, message):
    with pytest.raises(ValueError, match=message):
        Normalize(**kwargs)


def test_flatten_dict_order_and_errors():
    batch = {"b": np.arange(4.0).reshape(2, 2), "a": np.array([[9.0], [8.0]])}
    np.testing.assert_array_equal(FlattenDict(["a", "b"])(batch), [[9, 0, 1], [8, 2, 3]])
    with pytest.raises(KeyError, match="'c'"):
        FlattenDict(["a", "c"])(batch)
    with pytest.raises(TypeError, match="dict"):
        FlattenDict(["a"])(np.zeros((1, 2)))  # type: ignore[arg-type]
    with pytest.raises(ValueError, match="duplicate"):
        FlattenDict(["a", "a"])


def test_compose_applies_in_order():
    composed = Compose([FlattenDict(["x"]), Normalize([1.0], [1.0], epsilon=0.0)])
    np.testing.assert_allclose(composed({"x": np.array([[2.0]])}), [[1.0]])


def test_action_rescaling_maps_bounds_and_detects_identity():
    source, target = (
        spaces.Box(-1.0, 1.0, (2,)),
        spaces.Box(np.array([0.0, -4]), np.array([2.0, 4]), dtype=np.float64),
    )
    scale, offset = action_rescaling(source, target)
    np.testing.assert_allclose(np.array([[-1, -1], [1, 1]]) * scale + offset, [[0, -4], [2, 4]])
    assert action_rescaling(source, spaces.Box(-1.0, 1.0, (2,))) is None
    with pytest.raises(ValueError, match="high <= low"):
        action_rescaling(
            spaces.Box(np.array([1.0, 0]), np.array([1.0, 1]), dtype=np.float64), target
        )
