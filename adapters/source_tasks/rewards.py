"""Reward-modified source tasks for Hopper, Walker2d and HalfCheetah (Gymnasium v5).

Each wrapper recomputes the reward from the terms the v5 envs report in their step info
(``reward_forward``, ``reward_ctrl``, ``reward_survive``, ``x_velocity``), which already carry
their weights, and keeps the target task's reward under ``info["original_reward"]``.

Running backward needs no wrapper: pass ``forward_reward_weight=-1`` to the env (exact), and
``ctrl_cost_weight=...`` reweights the control cost.
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any, SupportsFloat

import gymnasium as gym

__all__ = ["RewardModifier", "TargetVelocityReward", "JumpReward", "make_reward_wrapper"]


class RewardModifier(gym.Wrapper[Any, Any, Any, Any]):
    """Base class: replace the reward, keep the original in ``info["original_reward"]``."""

    def step(self, action: Any) -> tuple[Any, SupportsFloat, bool, bool, dict[str, Any]]:
        """Step, and replace the reward by `modified_reward`."""
        obs, reward, terminated, truncated, info = self.env.step(action)
        info["original_reward"] = float(reward)
        return obs, self.modified_reward(float(reward), info), terminated, truncated, info

    def modified_reward(self, reward: float, info: dict[str, Any]) -> float:
        """Return the new reward from the original and the step info."""
        raise NotImplementedError


class TargetVelocityReward(RewardModifier):
    """Reward running at ``target`` m/s: ``survive + ctrl - weight * |x_velocity - target|``.

    Args:
        env: a Hopper, Walker2d or HalfCheetah v5 env.
        target: the target forward velocity (negative: backward).
        weight: weight of the velocity error.
    """

    def __init__(self, env: gym.Env[Any, Any], target: float, weight: float = 1.0) -> None:
        super().__init__(env)
        self.target = float(target)
        self.weight = float(weight)

    def modified_reward(self, reward: float, info: dict[str, Any]) -> float:
        """``survive + ctrl - weight * |v - target|``."""
        keep = reward - float(info["reward_forward"])  # survive (if any) + control cost
        return keep - self.weight * abs(float(info["x_velocity"]) - self.target)


class JumpReward(RewardModifier):
    """Reward height instead of progress: ``survive + ctrl + weight * (z - z_initial)``.

    Args:
        env: a Hopper, Walker2d or HalfCheetah v5 env (``qpos[1]`` is the root height).
        weight: weight of the height gain.
    """

    def __init__(self, env: gym.Env[Any, Any], weight: float = 10.0) -> None:
        super().__init__(env)
        self.weight = float(weight)

    def modified_reward(self, reward: float, info: dict[str, Any]) -> float:
        """``survive + ctrl + weight * height gain``."""
        base = self.env.unwrapped
        height = float(base.data.qpos[1] - base.init_qpos[1])  # type: ignore[attr-defined]
        return reward - float(info["reward_forward"]) + self.weight * height


_KINDS: dict[str, type[RewardModifier]] = {
    "target_velocity": TargetVelocityReward,
    "jump": JumpReward,
}


def make_reward_wrapper(env: gym.Env[Any, Any], spec: Mapping[str, Any]) -> gym.Env[Any, Any]:
    """Wrap ``env`` with the reward modifier described by ``spec``.

    Args:
        env: the env.
        spec: ``{"kind": "target_velocity", "target": 1.5}`` or ``{"kind": "jump"}``, with
            the wrapper's keyword arguments.

    Examples:
        >>> import gymnasium as gym
        >>> spec = {"kind": "target_velocity", "target": 1.0}
        >>> env = make_reward_wrapper(gym.make("Hopper-v5"), spec)
        >>> _ = env.reset(seed=0)
        >>> _, reward, _, _, info = env.step(env.action_space.sample())
        >>> "original_reward" in info and reward != info["original_reward"]
        True
    """
    options = dict(spec)
    kind = options.pop("kind", None)
    if kind not in _KINDS:
        raise ValueError(f"unknown reward modifier {kind!r}; choose from {sorted(_KINDS)}")
    try:
        return _KINDS[kind](env, **options)
    except TypeError as exc:
        raise ValueError(f"reward modifier {kind!r}: {exc}") from exc
