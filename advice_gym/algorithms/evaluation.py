"""Evaluating a student: alone (the paper's protocol, the headline) and as the guided policy
(its advisors kept at test time, IBRL's protocol), with the critic check beside the returns.

Every evaluation episode is reset with a seed derived from the evaluation's seed and the
episode's index, so two policies evaluated with the same seed meet the same start states.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

import gymnasium as gym
import numpy as np

from advice_gym.algorithms.critic_check import CriticCheck
from advice_gym.algorithms.td3 import TD3
from advice_gym.guided_env import AGENT, GuidedEnv

__all__ = [
    "Evaluation",
    "GuidedChoice",
    "episode_seed",
    "evaluate",
    "evaluate_guided",
    "evaluate_policies",
]

GuidedChoice = Callable[[Any, dict[str, Any], np.ndarray], int]
"""``choose(obs, info, mu(s))``: the index of the candidate that acts (an advisor's, or
``num_advisors`` for the student's own action)."""


def episode_seed(*parts: int) -> int:
    """A reset seed derived from ``parts`` (a run's seed and an episode's index, say).

    Examples:
        >>> episode_seed(0, 1) == episode_seed(0, 1) != episode_seed(1, 0)
        True
    """
    return int(np.random.SeedSequence(list(parts)).generate_state(1)[0])


def evaluate(
    agent: TD3,
    env: gym.Env[Any, Any],
    episodes: int,
    seed: int,
    *,
    values: CriticCheck | None = None,
) -> list[float]:
    """Returns of the student alone: deterministic ``mu(s)``, no advisors, no noise.

    Args:
        agent: the learner.
        env: the evaluation env.
        episodes: how many.
        seed: episode ``i`` is reset with a seed derived from ``seed`` and ``i``.
        values: when given, the critic's ``Q_1(s_t, a_t)`` at the visited states is compared
            there with the discounted return actually collected from them.

    Examples:
        >>> import gymnasium as gym
        >>> from advice_gym.algorithms import TD3, AgentConfig
        >>> env = gym.make("Pendulum-v1")
        >>> agent = TD3(3, env.action_space, AgentConfig(hidden_sizes=(16,)))
        >>> returns = evaluate(agent, env, episodes=2, seed=0)
        >>> len(returns), all(r < 0 for r in returns)  # Pendulum's returns are negative
        (2, True)
    """
    returns = []
    for episode in range(episodes):
        obs, _ = env.reset(seed=episode_seed(seed, episode))
        total, done, terminated = 0.0, False, False
        visited: list[tuple[Any, Any, float]] = []
        while not done:
            action = agent.act(obs)
            next_obs, reward, terminated, truncated, _ = env.step(action)
            if values is not None:
                visited.append((obs, action, float(reward)))
            total += float(reward)
            done = terminated or truncated
            obs = next_obs
        if values is not None:
            values.add_episode(agent, visited, terminated=bool(terminated))
        returns.append(total)
    return returns


def evaluate_guided(
    agent: TD3,
    env: GuidedEnv[Any, Any],
    episodes: int,
    seed: int,
    choose: GuidedChoice,
) -> tuple[list[float], float, list[int]]:
    """Returns of the guided policy: at every step ``choose(obs, info, mu(s))`` picks among the
    advice and the student's deterministic action, and the pick acts for that step (IBRL's
    protocol, for a user who keeps the advisors at deployment). ``info`` also holds
    ``episode_step``, the steps of the episode taken before this one. Episodes start as
    `evaluate`'s with the same ``seed``.

    Returns:
        The returns, the share of steps an advisor acted, and the episodes' lengths.
    """
    returns, lengths, advised, steps = [], [], 0, 0
    for episode in range(episodes):
        obs, info = env.reset(seed=episode_seed(seed, episode))
        total, done, t = 0.0, False, 0
        while not done:
            student = agent.act(obs)
            k = choose(obs, {**info, "episode_step": t}, student)
            t += 1
            if k < env.num_advisors:
                env.commit(k, steps=1)
            obs, reward, terminated, truncated, info = env.step(student)
            advised += int(info["acted_by"]) != AGENT
            steps += 1
            total += float(reward)
            done = terminated or truncated
        returns.append(total)
        lengths.append(t)
    return returns, advised / max(steps, 1), lengths


@dataclass(frozen=True)
class Evaluation:
    """What one evaluation measured: the student alone, the guided policy, the critic check."""

    returns: list[float]
    """The student alone, an episode each."""
    guided_returns: list[float] | None
    """The guided policy, an episode each (``None``: the method has none)."""
    guided_advice_share: float | None
    """The share of the guided policy's steps on which an advisor acted."""
    check: CriticCheck
    guided_lengths: list[int] | None = None
    """The guided policy's episodes' lengths, in steps."""

    @property
    def mean_return(self) -> float:
        """The student's mean return: the evaluation's score."""
        return float(np.mean(self.returns))

    def student_columns(self) -> dict[str, float]:
        """``eval_return`` and ``eval_return_std`` of ``metrics.csv``."""
        return {"eval_return": self.mean_return, "eval_return_std": float(np.std(self.returns))}

    def guided_columns(self) -> dict[str, float]:
        """``eval_return_guided`` and ``eval_guided_advice_share`` (none without a guided
        policy)."""
        if self.guided_returns is None or self.guided_advice_share is None:
            return {}
        return {
            "eval_return_guided": float(np.mean(self.guided_returns)),
            "eval_guided_advice_share": round(self.guided_advice_share, 4),
        }

    def critic_columns(self) -> dict[str, float]:
        """``eval_value_critic`` against ``eval_value_actual`` (none when no evaluated state
        counted: empty cells)."""
        if not np.isfinite(self.check.actual):
            return {}
        return {
            "eval_value_critic": round(self.check.critic, 4),
            "eval_value_actual": round(self.check.actual, 4),
        }


def evaluate_policies(
    agent: TD3,
    env: gym.Env[Any, Any],
    guided_env: GuidedEnv[Any, Any] | None,
    choose: GuidedChoice | None,
    *,
    episodes: int,
    seed: int,
    gamma: float,
) -> Evaluation:
    """One evaluation of a run: the student alone with the critic check, then the guided
    policy when there is one, both from the same start states.

    Args:
        agent: the learner.
        env: the evaluation env of the student alone.
        guided_env: the guided policy's evaluation env (``None``: no guided policy).
        choose: the guided policy's choice (see `evaluate_guided`).
        episodes: episodes of each policy.
        seed: the evaluation's seed.
        gamma: the discount of the critic check.

    Examples:
        >>> import gymnasium as gym
        >>> from advice_gym.algorithms import TD3, AgentConfig
        >>> env = gym.make("Pendulum-v1")
        >>> agent = TD3(3, env.action_space, AgentConfig(hidden_sizes=(16,)))
        >>> measured = evaluate_policies(agent, env, None, None, episodes=2, seed=0, gamma=0.9)
        >>> sorted({**measured.student_columns(), **measured.guided_columns()})
        ['eval_return', 'eval_return_std']
        >>> sorted(measured.critic_columns())  # Pendulum's 200 steps outlast gamma 0.9's horizon
        ['eval_value_actual', 'eval_value_critic']
        >>> later = evaluate_policies(agent, env, None, None, episodes=1, seed=0, gamma=0.99)
        >>> later.critic_columns()  # no state counts: gamma 0.99 looks 459 steps ahead
        {}
    """
    check = CriticCheck(gamma)
    returns = evaluate(agent, env, episodes, seed, values=check)
    guided, share, lengths = None, None, None
    if guided_env is not None and choose is not None:
        guided, share, lengths = evaluate_guided(agent, guided_env, episodes, seed, choose)
    return Evaluation(returns, guided, share, check, lengths)
