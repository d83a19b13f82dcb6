"""The random advisor: uniform actions over a ``Box``, reproducible from a seed."""

from __future__ import annotations

from typing import Any

import numpy as np
from gymnasium import spaces
from numpy.typing import NDArray

from advice_gym.advisors.base import observation_batch_size

__all__ = ["RandomAdvisor"]


class RandomAdvisor:
    """An advisor that proposes actions drawn uniformly from a bounded ``Box``.

    The LEA paper adds one to every advisor library (sec. 3.6) so that following advice never
    shuts exploration off. `GuidedEnv` seeds it from ``reset(seed=...)``.

    Args:
        action_space: a ``Box`` with finite bounds.
        name: the advisor's name.
        seed: initial seed of its generator.

    Examples:
        >>> from gymnasium import spaces
        >>> import numpy as np
        >>> advisor = RandomAdvisor(spaces.Box(-1.0, 1.0, (2,)), seed=0)
        >>> actions = advisor(np.zeros((4, 3)))
        >>> actions.shape, bool(np.all(np.abs(actions) <= 1.0))
        ((4, 2), True)
    """

    BLOCK = 1024
    """Rows drawn at once."""

    def __init__(self, action_space: spaces.Box, name: str = "random", seed: int | None = None):
        if not isinstance(action_space, spaces.Box):
            raise TypeError(
                f"RandomAdvisor needs a gymnasium.spaces.Box, got {type(action_space).__name__}"
            )
        if not action_space.is_bounded("both"):
            raise ValueError(f"RandomAdvisor {name!r}: the action space must have finite bounds")
        self._name = name
        self.action_space = action_space
        self._low = action_space.low.astype(np.float32)
        self._width = (action_space.high - action_space.low).astype(np.float32)
        self._rng = np.random.default_rng(seed)
        self._block = np.zeros((0, *self._low.shape), np.float32)
        self._next = 0

    @property
    def name(self) -> str:
        """The advisor's name."""
        return self._name

    def seed(self, seed: int | None) -> None:
        """Re-seed the generator; ``None`` draws fresh entropy."""
        self._rng = np.random.default_rng(seed)
        self._block = self._block[:0]
        self._next = 0

    def __call__(self, observations: Any) -> NDArray[np.float32]:
        """Return one uniform draw per observation in the batch.

        Draws are made ``BLOCK`` rows at a time and handed out in order: the same numbers as
        one draw per call (the generator is this advisor's own), at a fraction of the cost.
        """
        batch = observation_batch_size(observations)
        if self._next + batch > len(self._block):
            rows = max(self.BLOCK, batch)
            draws = self._rng.random((rows, *self._low.shape), dtype=np.float32)
            self._block = np.concatenate(
                [self._block[self._next :], self._low + draws * self._width]
            )
            self._next = 0
        out = self._block[self._next : self._next + batch]
        self._next += batch
        return out.copy()

    def __repr__(self) -> str:
        return f"RandomAdvisor(name={self._name!r}, shape={self.action_space.shape})"
