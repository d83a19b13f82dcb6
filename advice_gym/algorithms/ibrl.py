"""IBRL: Imitation Bootstrapped Reinforcement Learning (Hu et al. 2023), on any advisors.

At every step the agent acts with the candidate of higher value among its own (noisy) action
and the advice on offer, scored by the target critic; the Bellman target makes the same choice
at ``s'`` between the target actor's action and the stored next-state advice. The critic is
pessimistic: an ensemble (5 members with LayerNorm by default, as in the authors' state-based
configurations) whose target is the minimum over 2 members drawn at random at each update, and
the actor ascends the minimum over all members. With ``beta`` the choice is sampled from
``softmax(beta * Q)`` instead of taken by argmax, at acting and in the target alike.

It is LEA-V's rule (eq. 5 and 6) with reuse 1, commitment 1 and that pessimistic critic.
Acting scores the candidates with the members drawn for the latest update (the authors draw a
fresh pair for every call); before the first update, with all of them.
"""

from __future__ import annotations

from typing import Any, cast

import numpy as np
import torch
from gymnasium import spaces
from pydantic import BaseModel, ConfigDict, Field

from advice_gym.algorithms.common.config import AdviceConfig, AgentConfig
from advice_gym.algorithms.common.networks import Critic
from advice_gym.algorithms.lea import LEAV, soft_choice, soft_index
from advice_gym.algorithms.td3 import TD3
from advice_gym.guided_env import GuidedEnv

__all__ = ["IBRL", "IBRLOptions", "ibrl_act", "soft_choice"]


class IBRLOptions(BaseModel):
    """The options of ``ibrl`` (``advice.options``).

    Attributes:
        beta: ``None``: the higher-value candidate (argmax); a number: sample a candidate
            with probabilities ``softmax(beta * Q)`` (the authors' soft IBRL uses 10).
        ensemble: critic members.
        target_members: the target's minimum is over this many members drawn at random.
        layer_norm: LayerNorm in the critic's hidden layers.
    """

    model_config = ConfigDict(extra="forbid", frozen=True)

    beta: float | None = Field(None, gt=0.0)
    ensemble: int = Field(5, ge=1, le=16)
    target_members: int = Field(2, ge=1)

    layer_norm: bool = True

    def model_post_init(self, context: Any) -> None:
        """Refuse more target members than there are members."""
        if self.target_members > self.ensemble:
            raise ValueError(
                f"target_members ({self.target_members}) is more than ensemble ({self.ensemble})"
            )


class IBRL(LEAV):
    """IBRL's learner: LEA-V's target (or its soft version) on a pessimistic ensemble critic.

    Args:
        obs_size: as `TD3`.
        action_space: as `TD3`.
        config: as `TD3`; its critic keys are replaced by the options' ensemble.
        device: as `TD3`.
        options: the method's options.
    """

    def __init__(
        self,
        obs_size: int,
        action_space: spaces.Box,
        config: AgentConfig,
        device: str = "cpu",
        *,
        options: IBRLOptions,
    ) -> None:
        ensemble = {
            "n_critics": options.ensemble,
            "target_critics": options.target_members,
            "critic_layer_norm": options.layer_norm,
            "actor_q": "min",
        }
        super().__init__(obs_size, action_space, config.model_copy(update=ensemble), device)
        self.options: IBRLOptions = options  # type: ignore[assignment]

    commitment = 1
    """The steps an advisor acts once chosen: one, whatever ``advice.commitment`` says."""

    def choice_beta(self) -> float | None:
        """IBRL's ``beta``: ``None`` for the best candidate."""
        return self.options.beta

    @torch.no_grad()
    def choose(
        self,
        obs: np.ndarray,
        advice: np.ndarray,
        valid: np.ndarray,
        student_action: np.ndarray,
        rng: np.random.Generator | None,
    ) -> int:
        """IBRL's choice at one state: an index into the advice, or ``K`` for the student
        (by argmax without ``rng``, as at test time)."""
        k = advice.shape[0]
        candidates = np.concatenate(
            [np.reshape(advice, (k, -1)), np.reshape(student_action, (1, -1))]
        )
        values = self.choice_values(obs, candidates)
        values[:k][~np.asarray(valid, dtype=bool)] = -np.inf
        if self.options.beta is None or rng is None:
            return int(np.argmax(values))
        return soft_index(values, self.options.beta, rng)

    @torch.no_grad()
    def choice_values(self, obs: np.ndarray, candidates: np.ndarray) -> np.ndarray:
        """What the choice ranks: for each row of ``candidates`` ``(M, A)`` at the one state
        ``obs``, the minimum over the drawn members of the target critic -> ``(M,)``."""
        states = np.repeat(np.reshape(obs, (1, -1)), len(candidates), axis=0)
        critic = cast(Critic, self.critic_target)
        scored = critic.values(self.tensor(states), self.tensor(candidates), self._members)
        return cast(np.ndarray, scored.min(dim=0).values.cpu().numpy())


def ibrl_act(
    agent: TD3,
    obs: np.ndarray,
    info: dict[str, Any],
    guided: GuidedEnv[Any, Any] | None,
    rng: np.random.Generator,
    advice: AdviceConfig,
) -> np.ndarray:
    """IBRL's acting rule: the student's noisy action or an advisor's, whichever the target
    critic values more; an advisor's is executed for this one step."""
    student = agent.act(obs, rng)
    if guided is None or not isinstance(agent, IBRL):
        return student
    best = agent.choose(obs, info["advice"], info["advice_valid"], student, rng)
    if best < guided.num_advisors:
        guided.commit(best, steps=agent.commitment)
        return np.zeros_like(student)  # the wrapper executes the advisor's action
    return student
