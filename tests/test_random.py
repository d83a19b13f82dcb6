"""RandomAdvisor: bounds, batch shapes, seeding."""

from __future__ import annotations

import numpy as np
import pytest
from gymnasium import spaces

from advice_gym import RandomAdvisor


def test_draws_are_uniform_within_bounds():
    space = spaces.Box(np.array([-1.0, 0.0]), np.array([1.0, 10.0]), dtype=np.float64)
    draws = RandomAdvisor(space, seed=0)(np.zeros((20000, 4)))
    assert draws.shape == (20000, 2) and draws.dtype == np.float32
    assert np.all(draws >= space.low) and np.all(draws <= space.high)
    np.testing.assert_allclose(draws.mean(axis=0), [0.0, 5.0], atol=0.05)
    np.testing.assert_allclose(draws.std(axis=0), [2 / np.sqrt(12), 10 / np.sqrt(12)], rtol=0.02)


def test_seed_reproduces_and_dict_batches_work():
    space = spaces.Box(-1.0, 1.0, (3,))
    advisor = RandomAdvisor(space)
    advisor.seed(4)
    first = advisor({"a": np.zeros((2, 5))})
    advisor.seed(4)
    np.testing.assert_array_equal(first, advisor({"a": np.zeros((2, 5))}))
    assert first.shape == (2, 3)


def test_rejects_unbounded_or_non_box_spaces():
    with pytest.raises(ValueError, match="finite bounds"):
        RandomAdvisor(spaces.Box(-np.inf, np.inf, (2,)))
    with pytest.raises(TypeError, match="Box"):
        RandomAdvisor(spaces.Discrete(3))  # type: ignore[arg-type]


def test_block_draws_are_the_numbers_of_one_draw_per_call():
    space = spaces.Box(np.array([-2.0, 0.0], np.float32), np.array([2.0, 1.0], np.float32))
    advisor = RandomAdvisor(space, seed=3)
    low, width = space.low, space.high - space.low

    def expected(rng, rows):
        return low + rng.random((rows, 2), dtype=np.float32) * width

    rng = np.random.default_rng(3)
    for rows in [1] * (RandomAdvisor.BLOCK - 2) + [5, 3 * RandomAdvisor.BLOCK, 1]:  # boundaries
        np.testing.assert_array_equal(advisor(np.zeros((rows, 4))), expected(rng, rows))
    advisor.seed(7)  # a re-seed drops what was drawn ahead
    np.testing.assert_array_equal(advisor(np.zeros((2, 4))), expected(np.random.default_rng(7), 2))
