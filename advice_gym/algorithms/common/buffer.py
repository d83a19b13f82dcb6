"""A preallocated replay buffer, with room for the advice on offer at ``s`` and at ``s'``."""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import NDArray

__all__ = ["Batch", "ReplayBuffer"]


@dataclass
class Batch:
    """A sampled mini-batch (numpy arrays)."""

    obs: NDArray[np.float32]
    actions: NDArray[np.float32]
    rewards: NDArray[np.float32]
    next_obs: NDArray[np.float32]
    terminated: NDArray[np.float32]
    advice: NDArray[np.float32] | None
    advice_valid: NDArray[np.bool_] | None
    next_advice: NDArray[np.float32] | None
    next_advice_valid: NDArray[np.bool_] | None


class ReplayBuffer:
    """Ring buffer of transitions, all arrays allocated up front.

    Args:
        capacity: number of transitions kept.
        obs_size: flattened observation size.
        act_size: flattened action size.
        num_advisors: ``K``; 0 stores no advice.
        store_advice: keep the advice at ``s`` (LEA-P's imitation target).
        store_next_advice: keep the advice at ``s'`` (LEA-V's Bellman target).
    """

    def __init__(
        self,
        capacity: int,
        obs_size: int,
        act_size: int,
        *,
        num_advisors: int = 0,
        store_advice: bool = False,
        store_next_advice: bool = False,
    ) -> None:
        if capacity < 1:
            raise ValueError(f"replay capacity must be >= 1, got {capacity}")
        self.capacity = capacity
        self.obs = np.zeros((capacity, obs_size), np.float32)
        self.actions = np.zeros((capacity, act_size), np.float32)
        self.rewards = np.zeros(capacity, np.float32)
        self.next_obs = np.zeros((capacity, obs_size), np.float32)
        self.terminated = np.zeros(capacity, np.float32)
        k = num_advisors
        self.advice = np.zeros((capacity, k, act_size), np.float32) if store_advice else None
        self.advice_valid = np.zeros((capacity, k), bool) if store_advice else None
        self.next_advice = (
            np.zeros((capacity, k, act_size), np.float32) if store_next_advice else None
        )
        self.next_advice_valid = np.zeros((capacity, k), bool) if store_next_advice else None
        self.position = 0
        self.size = 0

    def __len__(self) -> int:
        return self.size

    def add(
        self,
        obs: NDArray[Any],
        action: NDArray[Any],
        reward: float,
        next_obs: NDArray[Any],
        terminated: bool,
        advice: tuple[NDArray[Any], NDArray[Any]] | None = None,
        next_advice: tuple[NDArray[Any], NDArray[Any]] | None = None,
    ) -> None:
        """Store one transition (``advice``/``next_advice``: ``(rows, valid)`` pairs)."""
        i = self.position
        self.obs[i] = obs.reshape(-1)
        self.actions[i] = np.asarray(action).reshape(-1)
        self.rewards[i] = reward
        self.next_obs[i] = next_obs.reshape(-1)
        self.terminated[i] = float(terminated)
        if self.advice is not None and self.advice_valid is not None and advice is not None:
            self.advice[i] = advice[0].reshape(self.advice.shape[1:])
            self.advice_valid[i] = advice[1]
        if (
            self.next_advice is not None
            and self.next_advice_valid is not None
            and next_advice is not None
        ):
            self.next_advice[i] = next_advice[0].reshape(self.next_advice.shape[1:])
            self.next_advice_valid[i] = next_advice[1]
        self.position = (i + 1) % self.capacity
        self.size = min(self.size + 1, self.capacity)

    def sample(self, batch_size: int, rng: np.random.Generator) -> Batch:
        """A uniform mini-batch (with replacement) of stored transitions."""
        idx = rng.integers(0, self.size, size=batch_size)

        def pick(array: NDArray[Any] | None) -> NDArray[Any] | None:
            return None if array is None else array[idx]

        return Batch(
            self.obs[idx],
            self.actions[idx],
            self.rewards[idx],
            self.next_obs[idx],
            self.terminated[idx],
            pick(self.advice),
            pick(self.advice_valid),
            pick(self.next_advice),
            pick(self.next_advice_valid),
        )

    def state_dict(self, limit: int | None = None) -> dict[str, Any]:
        """The filled part of the buffer and its counters (for checkpoints); with ``limit``,
        as it was when it held its first ``limit`` transitions (before it wrapped around)."""
        if limit is not None and not (0 <= limit <= self.size == self.position):
            raise ValueError(f"cannot cut a buffer of {self.size} transitions to {limit}")
        n = self.size if limit is None else limit
        arrays = {
            name: getattr(self, name)[:n].copy()
            for name in (
                "obs",
                "actions",
                "rewards",
                "next_obs",
                "terminated",
                "advice",
                "advice_valid",
                "next_advice",
                "next_advice_valid",
            )
            if getattr(self, name) is not None
        }
        position = self.position if limit is None else n
        return {"arrays": arrays, "position": position, "size": n}

    def load_state_dict(self, state: dict[str, Any]) -> None:
        """Restore what `state_dict` saved."""
        for name, array in state["arrays"].items():
            target = getattr(self, name)
            if target is None or target.shape[1:] != array.shape[1:]:
                raise ValueError(f"checkpoint buffer field {name!r} does not fit this buffer")
            target[: len(array)] = array
        self.position = int(state["position"])
        self.size = int(state["size"])
