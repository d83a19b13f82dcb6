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

    @property
    def name(self) -> str:
        """The advisor's name."""
        return self._name

    def seed(self, seed: int | None) -> None:
        """Re-seed the generator; ``None`` draws fresh entropy."""
        self._rng = np.random.default_rng(seed)

    def __call__(self, observations: Any) -> NDArray[np.float32]:
        """Return one uniform draw per observation in the batch."""
        batch = observation_batch_size(observations)
        draws = self._rng.random((batch, *self._low.shape), dtype=np.float32)
        return self._low + draws * self._width

    def __repr__(self) -> str:
        return f"RandomAdvisor(name={self._name!r}, shape={self.action_space.shape})"
