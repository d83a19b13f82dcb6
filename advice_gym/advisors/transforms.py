"""Observation transforms applied per advisor, and the affine map between action bounds.

An advisor trained elsewhere often saw its observations differently from the target env:
normalised with running statistics, or flattened from a dm_control ``Dict`` in another key
order. These small callables reproduce what it saw; `action_rescaling` maps its
action bounds onto the environment's.
"""

from __future__ import annotations

from collections.abc import Callable, Mapping, Sequence
from typing import Any

import numpy as np
from gymnasium import spaces
from numpy.typing import ArrayLike, NDArray

__all__ = ["Normalize", "FlattenDict", "Compose", "action_rescaling"]


class Normalize:
    """Normalise observations: ``clip((obs - mean) / sqrt(var + epsilon), -clip, clip)``.

    This is the transform of Stable-Baselines3's ``VecNormalize`` and of most running
    mean/std normalisers.

    Args:
        mean: per-feature mean, shape ``obs_shape``.
        var: per-feature variance, same shape.
        clip: bound on the normalised values; ``None`` for no clipping.
        epsilon: added to the variance.

    Examples:
        >>> import numpy as np
        >>> norm = Normalize(mean=[1.0, 2.0], var=[4.0, 1.0], clip=5.0, epsilon=0.0)
        >>> norm(np.array([[3.0, 2.0]]))
        array([[1., 0.]], dtype=float32)
    """

    def __init__(
        self,
        mean: ArrayLike,
        var: ArrayLike,
        *,
        clip: float | None = 10.0,
        epsilon: float = 1e-8,
    ) -> None:
        mean_arr = np.asarray(mean, dtype=np.float64)
        var_arr = np.asarray(var, dtype=np.float64)
        if mean_arr.shape != var_arr.shape:
            raise ValueError(
                f"Normalize: mean has shape {mean_arr.shape} but var has shape {var_arr.shape}"
            )
        if not (np.all(np.isfinite(mean_arr)) and np.all(np.isfinite(var_arr))):
            raise ValueError("Normalize: mean and var must be finite")
        if np.any(var_arr < 0):
            raise ValueError("Normalize: var must be non-negative")
        if clip is not None and clip <= 0:
            raise ValueError(f"Normalize: clip must be positive or None, got {clip}")
        self.mean = mean_arr.astype(np.float32)
        self.scale = (1.0 / np.sqrt(var_arr + epsilon)).astype(np.float32)
        self.clip = clip

    def __call__(self, observations: NDArray[Any]) -> NDArray[np.float32]:
        """Return the normalised batch, float32."""
        out = (np.asarray(observations, dtype=np.float32) - self.mean) * self.scale
        if self.clip is not None:
            np.clip(out, -self.clip, self.clip, out=out)
        return out

    def __repr__(self) -> str:
        return f"Normalize(shape={self.mean.shape}, clip={self.clip})"


class FlattenDict:
    """Flatten a batch of ``Dict`` observations by concatenating its entries in a given order.

    Gymnasium's ``FlattenObservation`` orders keys alphabetically, dm_control's own
    ``flat_observation`` keeps the task's order: an advisor trained on one needs its order.

    Args:
        keys: the keys, in the order the advisor expects.

    Examples:
        >>> import numpy as np
        >>> flat = FlattenDict(["velocity", "position"])
        >>> flat({"position": np.zeros((1, 2)), "velocity": np.ones((1, 1))})
        array([[1., 0., 0.]])
    """

    def __init__(self, keys: Sequence[str]) -> None:
        if not keys:
            raise ValueError("FlattenDict: keys must not be empty")
        if len(set(keys)) != len(keys):
            raise ValueError(f"FlattenDict: duplicate keys in {list(keys)}")
        self.keys = tuple(keys)

    def __call__(self, observations: Mapping[str, NDArray[Any]]) -> NDArray[Any]:
        """Concatenate ``observations[key]`` flattened past the batch axis, for each key."""
        if not isinstance(observations, Mapping):
            raise TypeError(
                f"FlattenDict expects a dict of batched arrays, got {type(observations).__name__}"
            )
        missing = [key for key in self.keys if key not in observations]
        if missing:
            raise KeyError(
                f"FlattenDict: observation has no key(s) {missing}; it has {sorted(observations)}"
            )
        parts = [np.asarray(observations[key]) for key in self.keys]
        batch = parts[0].shape[0] if parts[0].ndim else 1
        return np.concatenate([p.reshape(batch, -1) for p in parts], axis=1)

    def __repr__(self) -> str:
        return f"FlattenDict(keys={list(self.keys)})"


class Compose:
    """Apply several observation transforms in order.

    Examples:
        >>> import numpy as np
        >>> t = Compose([FlattenDict(["a"]), Normalize(mean=[1.0], var=[1.0], epsilon=0.0)])
        >>> t({"a": np.array([[3.0]])})
        array([[2.]], dtype=float32)
    """

    def __init__(self, transforms: Sequence[Callable[[Any], Any]]) -> None:
        self.transforms = tuple(transforms)

    def __call__(self, observations: Any) -> Any:
        """Return the observations passed through every transform."""
        for transform in self.transforms:
            observations = transform(observations)
        return observations

    def __repr__(self) -> str:
        return f"Compose({list(self.transforms)})"


def action_rescaling(
    source: spaces.Box, target: spaces.Box, *, who: str = "advisor"
) -> tuple[NDArray[np.float32], NDArray[np.float32]] | None:
    """Return ``(scale, offset)`` such that ``target_action = source_action * scale + offset``.

    The map sends ``source.low`` to ``target.low`` and ``source.high`` to ``target.high``,
    per dimension. Returns ``None`` when the two boxes have the same bounds (no rescaling).

    Args:
        source: the bounds the advisor's actions live in.
        target: the environment's action space.
        who: the name used in error messages.

    Raises:
        ValueError: if the shapes differ, or bounds differ and are not finite, or a source
            dimension has ``high <= low``.

    Examples:
        >>> from gymnasium import spaces
        >>> import numpy as np
        >>> scale, offset = action_rescaling(spaces.Box(-1, 1, (2,)), spaces.Box(0, 4, (2,)))
        >>> np.array([[-1.0, 1.0]]) * scale + offset
        array([[0., 4.]])
    """
    if source.shape != target.shape:
        raise ValueError(
            f"{who}: its action space has shape {source.shape} but the environment's has "
            f"shape {target.shape}; the actions cannot be mapped"
        )
    if np.array_equal(source.low, target.low) and np.array_equal(source.high, target.high):
        return None
    bounds = (source.low, source.high, target.low, target.high)
    if not all(np.all(np.isfinite(b)) for b in bounds):
        raise ValueError(
            f"{who}: its action bounds [{source.low}, {source.high}] differ from the "
            f"environment's [{target.low}, {target.high}] and are not all finite, so they "
            "cannot be rescaled"
        )
    width = source.high.astype(np.float64) - source.low
    if np.any(width <= 0):
        raise ValueError(f"{who}: its action space has high <= low in some dimension")
    scale = (target.high.astype(np.float64) - target.low) / width
    offset = target.low - source.low * scale
    return scale.astype(np.float32), offset.astype(np.float32)
