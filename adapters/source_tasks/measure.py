"""How good an advisor is on a task: returns, discounted returns and forward progress.

A source-task advisor's return on the target can mislead: on Hopper an advisor that stands
still collects the alive bonus (about 1,000 over 1,000 steps) while moving nowhere. So an
advisor is measured by its undiscounted return, its discounted return from the start state,
and, where the task reports ``x_position``, the distance it covered and its mean forward
velocity.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

import gymnasium as gym
import numpy as np

from advice_gym.advisors.base import Advisor
from advice_gym.advisors.library import AdvisorLibrary

__all__ = ["measure_advisor"]


def measure_advisor(
    advisor: Advisor,
    make_env: Callable[[], gym.Env[Any, Any]],
    *,
    episodes: int = 10,
    seed: int = 0,
    gamma: float = 0.99,
) -> dict[str, float]:
    """Run the advisor alone, deterministically, and summarise its episodes.

    Its actions mean what they do in a `GuidedEnv` (the same
    `AdvisorLibrary` mapping).

    Args:
        advisor: the policy.
        make_env: builds the task.
        episodes: how many episodes, reset with seeds ``seed, seed + 1, ...``.
        seed: the first reset seed.
        gamma: the discount of ``discounted_return``.

    Returns:
        Means over the episodes: ``return``, ``discounted_return``, ``length``, and where the
        task has ``x_position`` in its info, ``x_distance`` (final minus initial position) and
        ``x_velocity`` (distance over simulated time, when the env has ``dt``).

    Examples:
        >>> import gymnasium as gym, numpy as np
        >>> from advice_gym import CallableAdvisor
        >>> idle = CallableAdvisor(lambda obs: np.zeros((len(obs), 3)), name="idle")
        >>> m = measure_advisor(idle, lambda: gym.make("Hopper-v5"), episodes=2)
        >>> sorted(m)
        ['discounted_return', 'length', 'return', 'x_distance', 'x_velocity']
        >>> abs(m["x_distance"]) < 0.5  # standing still goes nowhere
        True
    """
    env = make_env()
    space = env.action_space
    if not isinstance(space, gym.spaces.Box):
        raise ValueError(f"measure_advisor needs a Box action space, got {type(space).__name__}")
    library = AdvisorLibrary([advisor], space)
    totals: dict[str, list[float]] = {}
    for episode in range(episodes):
        obs, info = env.reset(seed=seed + episode)
        start = info.get("x_position")
        ret = discounted = 0.0
        steps, done = 0, False
        while not done:
            batch = (
                {k: np.asarray(v)[None] for k, v in obs.items()}
                if isinstance(obs, dict)
                else np.asarray(obs)[None]
            )
            advice, _ = library(batch)
            obs, reward, terminated, truncated, info = env.step(advice[0, 0])
            ret += float(reward)
            discounted += gamma**steps * float(reward)
            steps += 1
            done = terminated or truncated
        row = {"return": ret, "discounted_return": discounted, "length": float(steps)}
        if start is not None and "x_position" in info:
            row["x_distance"] = float(info["x_position"]) - float(start)
            dt = getattr(env.unwrapped, "dt", None)
            if dt:
                row["x_velocity"] = row["x_distance"] / (steps * float(dt))
        for key, value in row.items():
            totals.setdefault(key, []).append(value)
    env.close()
    return {key: float(np.mean(values)) for key, values in totals.items()}
