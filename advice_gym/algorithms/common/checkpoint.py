"""Atomic checkpoints that load with ``torch.load(weights_only=True)``."""

from __future__ import annotations

import copy
from pathlib import Path
from typing import Any

import numpy as np
import torch

from advice_gym.algorithms.common.buffer import ReplayBuffer
from advice_gym.files import atomic_write

__all__ = ["EpisodeBoundary", "save_checkpoint", "load_checkpoint", "to_tensors", "to_numpy"]


def to_tensors(value: Any) -> Any:
    """Replace numpy arrays by tensors, recursively (tensors load without unpickling code)."""
    if isinstance(value, np.ndarray):
        return torch.from_numpy(np.ascontiguousarray(value))
    if isinstance(value, dict):
        return {k: to_tensors(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return type(value)(to_tensors(v) for v in value)
    return value


def to_numpy(value: Any) -> Any:
    """Inverse of `to_tensors` for the buffer arrays."""
    if isinstance(value, torch.Tensor):
        return value.numpy()
    if isinstance(value, dict):
        return {k: to_numpy(v) for k, v in value.items()}
    return value


def save_checkpoint(path: Path, state: dict[str, Any]) -> None:
    """Write ``state`` to ``path`` atomically (see `advice_gym.files.atomic_write`)."""
    tensors = to_tensors(state)
    atomic_write(path, lambda handle: torch.save(tensors, handle))


def load_checkpoint(path: Path) -> dict[str, Any]:
    """Read a checkpoint written by `save_checkpoint` (weights only, no code runs)."""
    try:
        return torch.load(path, map_location="cpu", weights_only=True)
    except Exception as exc:
        raise ValueError(f"{path}: not a readable advice-gym checkpoint ({exc})") from exc


class EpisodeBoundary:
    """The state of a run between two episodes, kept near the run's end for its final
    checkpoint: a run continued to more steps then repeats the end of this one exactly
    (a run's state is reproducible only between episodes).

    The state is kept without the buffer; the final checkpoint writes the buffer as it was
    then, which the buffer still holds unless it has wrapped around since.
    """

    def __init__(self) -> None:
        self.state: dict[str, Any] | None = None
        self.buffer_size = 0

    def remember(self, state: dict[str, Any], buffer_size: int) -> None:
        """Keep ``state`` (whose learner is copied) and the buffer's size then."""
        self.state = {**state, "agent": copy.deepcopy(state["agent"])}
        self.buffer_size = buffer_size

    def save(self, path: Path, buffer: ReplayBuffer) -> bool:
        """Write the kept state, with the first ``buffer_size`` transitions of ``buffer``, to
        ``path``; false (nothing written) when no state is kept or the buffer has wrapped."""
        if self.state is None or not buffer.position == len(buffer) < buffer.capacity:
            return False
        save_checkpoint(path, {**self.state, "buffer": buffer.state_dict(limit=self.buffer_size)})
        return True
