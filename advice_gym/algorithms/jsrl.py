"""JSRL: Jump-Start Reinforcement Learning (Uchendu et al. 2022), with an advisor as guide.

The guide (the library's one advisor) acts for the first ``h`` steps of each episode and the
student after that, with its exploration noise; the student learns off-policy from every
transition, the guide's included. ``h`` runs through ``stages + 1`` values from the largest
down to 0. The largest is ``max_horizon``: a number of steps, the task's time limit (``None``,
the default), or the guide's own episode length, as JSRL's curriculum starts: ``guide`` (its
longest) or ``guide-mean`` (its mean). With either, the guide acts whole episodes until the
first evaluation, whose combined policy is then the guide alone: its episodes there set the
largest ``h``. With the ``curriculum`` strategy ``h`` steps down after an evaluation of the
student alone whose return reaches the best so far, less ``tolerance`` times its size; with
``random``, each episode draws ``h`` uniformly below the largest value.

Each evaluation scores two policies: the student alone (the headline, ``eval_return``) and
the combined one, the guide for the first ``h`` steps of each episode and the student's
deterministic action after (``eval_return_guided``, at the current ``h``). Which of the two
moves the curriculum is the ``judge`` option: ``student`` (the default), or ``combined``, the
rule of the library ``jumpstart-rl``, whose evaluations score the combined policy.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Annotated, Any, Literal

import numpy as np
from gymnasium import spaces
from pydantic import BaseModel, ConfigDict, Field

from advice_gym.algorithms.common.config import AdviceConfig, AgentConfig
from advice_gym.algorithms.td3 import TD3
from advice_gym.guided_env import NO_ACTION, GuidedEnv

__all__ = ["JSRL", "JSRLOptions", "jsrl_act", "jsrl_choice"]

DEFAULT_HORIZON = 1000
"""``h``'s first value when neither ``max_horizon`` nor the task's time limit says one."""


class JSRLOptions(BaseModel):
    """The options of ``jsrl`` (``advice.options``).

    Attributes:
        strategy: ``curriculum`` (``h`` steps down as the student improves) or ``random``.
        stages: the number of steps from the largest ``h`` to 0.
        max_horizon: the largest ``h``: steps; ``None``: the task's time limit; ``guide``: the
            guide's longest episode at the first evaluation; ``guide-mean``: the mean length
            of its episodes there, rounded.
        tolerance: ``curriculum``: step down when an evaluation reaches
            ``best - tolerance * |best|``.
        judge: ``curriculum``: whose evaluation returns decide the steps, ``student`` (the
            student alone) or ``combined`` (the guide for ``h`` steps, then the student).
    """

    model_config = ConfigDict(extra="forbid", frozen=True)

    strategy: Literal["curriculum", "random"] = "curriculum"
    stages: int = Field(10, ge=1)
    max_horizon: Annotated[int, Field(ge=1)] | Literal["guide", "guide-mean"] | None = None
    tolerance: float = Field(0.05, ge=0.0)
    judge: Literal["student", "combined"] = "student"


class JSRL(TD3):
    """TD3 with JSRL's guide horizon, kept with the learner in checkpoints.

    Examples:
        >>> import gymnasium as gym
        >>> agent = JSRL(3, gym.make("Pendulum-v1").action_space, AgentConfig(hidden_sizes=(8,)),
        ...              options=JSRLOptions(stages=4, max_horizon=200))
        >>> agent.horizons, agent.horizon
        ([200, 150, 100, 50, 0], 200)
        >>> [agent.after_evaluation(r)["jsrl_horizon"] for r in (-900, -950, -800, -700)]
        [200.0, 200.0, 150.0, 100.0]

        Judged on the combined policy, the curriculum reads the second return:

        >>> agent = JSRL(3, gym.make("Pendulum-v1").action_space, AgentConfig(hidden_sizes=(8,)),
        ...              options=JSRLOptions(stages=4, max_horizon=200, judge="combined"))
        >>> [agent.after_evaluation(-900, guided)["jsrl_horizon"] for guided in (-300, -250)]
        [200.0, 150.0]

        From the guide's own episode length: the first evaluation's longest guided episode
        (here 83 steps) sets the largest ``h``:

        >>> agent = JSRL(3, gym.make("Pendulum-v1").action_space, AgentConfig(hidden_sizes=(8,)),
        ...              options=JSRLOptions(stages=4, max_horizon="guide"))
        >>> agent.episode_horizon(200, np.random.default_rng(0))  # before: whole episodes
        200
        >>> agent.after_evaluation(-900, -300, guided_lengths=[80, 83, 79])
        {'jsrl_horizon': 83.0}
        >>> agent.horizons
        [83, 62, 42, 21, 0]

        Or from the mean of the guide's episodes:

        >>> agent = JSRL(3, gym.make("Pendulum-v1").action_space, AgentConfig(hidden_sizes=(8,)),
        ...              options=JSRLOptions(stages=4, max_horizon="guide-mean"))
        >>> agent.after_evaluation(-900, -300, guided_lengths=[80, 83, 79])
        {'jsrl_horizon': 81.0}
    """

    def __init__(
        self,
        obs_size: int,
        action_space: spaces.Box,
        config: AgentConfig,
        device: str = "cpu",
        *,
        options: JSRLOptions,
    ) -> None:
        super().__init__(obs_size, action_space, config, device)
        self.options = options
        self.max_horizon = options.max_horizon if isinstance(options.max_horizon, int) else None
        self.guide_measured = options.max_horizon not in ("guide", "guide-mean")
        """Whether the largest ``h`` is set (``guide`` and ``guide-mean``: after the first
        evaluation)."""
        self.stage = 0
        self.best = -np.inf

    @property
    def horizons(self) -> list[int]:
        """``h``'s values, largest first, ending at 0 (empty until the largest is known)."""
        if self.max_horizon is None:
            return []
        n = self.options.stages
        return [round(self.max_horizon * (n - i) / n) for i in range(n + 1)]

    @property
    def horizon(self) -> int:
        """The current ``h`` of the curriculum."""
        return self.horizons[self.stage] if self.max_horizon is not None else 0

    def episode_horizon(self, time_limit: int | None, rng: np.random.Generator) -> int:
        """``h`` for an episode that starts now."""
        if self.max_horizon is None:
            self.max_horizon = int(time_limit or DEFAULT_HORIZON)
        if not self.guide_measured:  # the guide acts whole episodes until it is measured
            return self.max_horizon
        if self.options.strategy == "random":
            return int(rng.integers(0, self.max_horizon))
        return self.horizon

    def after_evaluation(
        self,
        student_return: float,
        guided_return: float | None = None,
        guided_lengths: Sequence[int] | None = None,
    ) -> dict[str, float]:
        """The curriculum's step: down one stage when the judged return (``judge``) reaches
        the tolerated best. With ``max_horizon: guide`` (or ``guide-mean``), the first
        evaluation sets the largest ``h`` to the longest (or the rounded mean) of
        ``guided_lengths`` (the guide alone, then) instead.

        Raises:
            ValueError: ``judge`` is ``combined`` and no combined return was measured, or
                ``max_horizon`` is measured from the guide and no guided episode was.
        """
        if not self.guide_measured:
            if not guided_lengths:
                raise ValueError(
                    f"max_horizon {self.options.max_horizon!r} needs the guided policy's "
                    "episode lengths"
                )
            mean = self.options.max_horizon == "guide-mean"
            measured = round(float(np.mean(guided_lengths))) if mean else max(guided_lengths)
            self.max_horizon, self.guide_measured = max(int(measured), 1), True
        if self.options.strategy == "curriculum":
            judged = student_return
            if self.options.judge == "combined":
                if guided_return is None:
                    raise ValueError("judge 'combined' needs the combined policy's return")
                judged = guided_return
            if self.best == -np.inf:
                self.best = judged
            elif judged >= self.best - self.options.tolerance * abs(self.best):
                self.stage = min(self.stage + 1, self.options.stages)
            self.best = max(self.best, judged)
        return {"jsrl_horizon": float(self.horizon)}

    def extra_state(self) -> dict[str, Any]:
        """The curriculum's position."""
        return {
            "stage": self.stage,
            "best": float(self.best),
            "max_horizon": self.max_horizon or 0,
            "guide_measured": self.guide_measured,
        }

    def load_extra_state(self, state: dict[str, Any]) -> None:
        """Restore `extra_state`."""
        if state:
            self.stage, self.best = int(state["stage"]), float(state["best"])
            self.max_horizon = int(state["max_horizon"]) or None
            self.guide_measured = bool(state.get("guide_measured", True))


def jsrl_act(
    agent: TD3,
    obs: np.ndarray,
    info: dict[str, Any],
    guided: GuidedEnv[Any, Any] | None,
    rng: np.random.Generator,
    advice: AdviceConfig,
) -> np.ndarray:
    """JSRL's acting rule: at an episode's first step, hand the next ``h`` steps to the guide
    (advisor 0); the student acts, with its noise, once they are over."""
    if guided is not None and isinstance(agent, JSRL) and int(info["acted_by"]) == NO_ACTION:
        time_limit = getattr(guided.spec, "max_episode_steps", None)
        h = agent.episode_horizon(time_limit, rng)
        if h > 0:
            guided.commit(0, steps=h)
            return np.zeros(agent.act_size, np.float32)  # the wrapper executes the guide
    return agent.act(obs, rng)


def jsrl_choice(
    agent: TD3, obs: np.ndarray, info: dict[str, Any], advice: AdviceConfig, student: np.ndarray
) -> int:
    """JSRL's combined policy at test time: the guide (advisor 0) for the first ``h`` steps of
    the episode (``info["episode_step"]`` counts them), the student after; the guide alone
    while its episode length is being measured (``guide``, ``guide-mean``)."""
    if isinstance(agent, JSRL) and not agent.guide_measured:
        return 0
    horizon = agent.horizon if isinstance(agent, JSRL) else 0
    return 0 if int(info["episode_step"]) < horizon else len(info["advice"])
