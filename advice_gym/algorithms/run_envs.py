"""The envs of one training run: where its student trains and where it is evaluated."""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass
from typing import Any

import gymnasium as gym

from advice_gym.advisors.base import Advisor
from advice_gym.algorithms.common.config import TrainConfig
from advice_gym.algorithms.methods import Method
from advice_gym.guided_env import GuidedEnv

__all__ = ["RunEnvs"]


@dataclass
class RunEnvs:
    """A run's training env and evaluation envs.

    Attributes:
        env: where the student trains: ``guided`` for a method that takes advice, else the
            bare env.
        guided: the training `GuidedEnv` (``None`` for a method without advice).
        eval_env: the student alone is evaluated there.
        eval_guided: the guided policy's evaluation, around ``eval_env`` and committing one
            step at a time (``None`` for a method without a guided choice).
        action_space, observation_space: the task's, both `gymnasium.spaces.Box`.
    """

    env: gym.Env[Any, Any]
    guided: GuidedEnv[Any, Any] | None
    eval_env: gym.Env[Any, Any]
    eval_guided: GuidedEnv[Any, Any] | None
    action_space: gym.spaces.Box
    observation_space: gym.spaces.Box

    @property
    def advisor_names(self) -> list[str]:
        """The advisors of the training env, the random one included ([] without advice)."""
        return list(self.guided.advisor_names) if self.guided is not None else []

    @classmethod
    def build(
        cls,
        config: TrainConfig,
        method: Method,
        advisors: Sequence[Advisor],
        factory: Callable[[], gym.Env[Any, Any]],
    ) -> RunEnvs:
        """The envs ``method`` trains and evaluates on, each made by ``factory``.

        Raises:
            ValueError: the task's observations or actions are not `Box` spaces.
        """
        base = factory()
        space, obs_space = base.action_space, base.observation_space
        if not isinstance(space, gym.spaces.Box) or not isinstance(obs_space, gym.spaces.Box):
            raise ValueError(
                f"{config.env_id} has {type(obs_space).__name__} observations and "
                f"{type(space).__name__} actions; the trainer needs Box spaces"
            )
        random_advisor = method.offers_random_advisor(config.advice)
        guided = None
        if method.guided:
            guided = GuidedEnv(
                base,
                advisors,
                commitment=config.advice.commitment,
                random_advisor=random_advisor,
            )
        eval_env = factory()
        eval_guided = None
        if method.guided and method.guided_choice is not None:
            eval_guided = GuidedEnv(eval_env, advisors, commitment=1, random_advisor=random_advisor)
        return cls(
            env=base if guided is None else guided,
            guided=guided,
            eval_env=eval_env,
            eval_guided=eval_guided,
            action_space=space,
            observation_space=obs_space,
        )
