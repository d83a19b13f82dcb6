"""The source task's action bounds of a format that outputs actions in ``[-1, 1]``."""

from __future__ import annotations

import numpy as np
from gymnasium import spaces
from numpy.typing import ArrayLike

from adapters.formats.registry import Option

__all__ = ["BOUND_OPTION", "bounds_box"]

BOUND_OPTION = Option(
    (float, int, list), "the source task's action bound(s), a number or one per dimension"
)
"""The ``low`` and ``high`` options of the formats that take them."""


def bounds_box(
    action_space: spaces.Box, low: ArrayLike | None, high: ArrayLike | None
) -> spaces.Box:
    """``[low, high]``, each a number or one per dimension and defaulting to the target's
    bound, broadcast to the target's shape.

    Raises:
        ValueError: bounds that are not finite, or ``low >= high`` in some dimension.

    Examples:
        >>> target = spaces.Box(-1.0, 1.0, (2,))
        >>> bounds_box(target, None, [2, 3]).high.tolist()
        [2.0, 3.0]
        >>> bounds_box(target, 2.0, None)
        Traceback (most recent call last):
        ...
        ValueError: action bounds must be finite with low < high, got [2. 2.] and [1. 1.]
    """
    lo = action_space.low if low is None else np.asarray(low, dtype=np.float64)
    hi = action_space.high if high is None else np.asarray(high, dtype=np.float64)
    lo = np.broadcast_to(lo, action_space.shape).astype(np.float32)
    hi = np.broadcast_to(hi, action_space.shape).astype(np.float32)
    if not np.all(np.isfinite([lo, hi])) or np.any(hi <= lo):
        raise ValueError(f"action bounds must be finite with low < high, got {lo} and {hi}")
    return spaces.Box(lo, hi, action_space.shape)
