"""The critic set beside what it estimates: its values at evaluated states against the
discounted returns actually collected from them (see `advice_gym.algorithms.evaluate`)."""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any, cast

import numpy as np

from advice_gym.algorithms.common.networks import Critic
from advice_gym.algorithms.td3 import TD3

__all__ = ["CriticCheck"]


class CriticCheck:
    """The critic's values at evaluated states against the discounted returns that followed.

    For each state ``s_t`` of an evaluation episode, ``Q_1(s_t, a_t)`` (the student's action)
    is set beside ``G_t = sum_k gamma^k r_(t+k)``, the return collected from ``s_t`` on. A
    state counts when ``G_t`` is the value it estimates: the episode ended by termination, or
    at least `horizon` steps remained before its time limit (the uncounted rest then weighs at
    most 1% of a return). Their means, `critic` and `actual`, show whether the critic over- or
    underestimates what the policy achieves.

    Args:
        gamma: the discount.

    Examples:
        >>> CriticCheck(0.99).horizon  # gamma ** 459 < 0.01
        459
    """

    def __init__(self, gamma: float) -> None:
        self.gamma = gamma
        self.horizon = int(np.ceil(np.log(0.01) / np.log(gamma))) if 0 < gamma < 1 else 0
        self._critic: list[float] = []
        self._actual: list[float] = []

    def add_episode(
        self, agent: TD3, visited: Sequence[tuple[Any, Any, float]], *, terminated: bool
    ) -> None:
        """Score one episode's ``(obs, action, reward)`` steps."""
        if self.gamma >= 1 and not terminated:
            return
        counted = len(visited) if terminated else max(0, len(visited) - self.horizon)
        if counted == 0:
            return
        to_go = np.zeros(len(visited) + 1)
        for t in range(len(visited) - 1, -1, -1):
            to_go[t] = visited[t][2] + self.gamma * to_go[t + 1]
        obs = agent.tensor(np.stack([np.reshape(v[0], -1) for v in visited[:counted]]))
        actions = agent.tensor(np.stack([np.reshape(v[1], -1) for v in visited[:counted]]))
        q = cast(Critic, agent.critic).values(obs, actions)[0].cpu().numpy()
        self._critic += q.tolist()
        self._actual += to_go[:counted].tolist()

    @property
    def critic(self) -> float:
        """Mean ``Q_1`` over the counted states (``nan`` when none counted)."""
        return float(np.mean(self._critic)) if self._critic else float("nan")

    @property
    def actual(self) -> float:
        """Mean discounted return from the counted states (``nan`` when none counted)."""
        return float(np.mean(self._actual)) if self._actual else float("nan")
