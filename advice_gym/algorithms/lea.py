"""LEA: learning from a library of advisors with the critic (LEA-V) or by imitation (LEA-P).

Both act with the guiding policy of eq. 5: the best of the advice on offer and the student's
own action, scored by the critic; when an advisor's action wins, the agent commits to that
advisor for ``C`` steps through `advice_gym.GuidedEnv.commit`.

* **LEA-V** (critic-based) changes the Bellman target (eq. 6): the value at ``s'`` is the best
  of ``Q'(s', a)`` over the advice at ``s'`` and ``mu'(s')``. The advice at ``s'`` is the
  ``info["advice"]`` returned with ``s'``, stored with the transition, so updates run no
  advisor: exact for deterministic advisors. For the random advisor the stored row is the one
  uniform draw that was on offer at ``s'``. The actor is trained as in DDPG (eq. 1).
* **LEA-P** (actor-based) keeps DDPG's target and adds to the actor loss
  ``beta_A * mean_i ||mu(s_i) - a*_i||^2`` with ``a*_i`` the best of the advice at ``s_i`` and
  ``mu(s_i)`` (eq. 2): a per-sample squared norm, averaged over the batch.
"""

from __future__ import annotations

from typing import Any, Literal

import numpy as np
import torch
from gymnasium import spaces
from pydantic import BaseModel, ConfigDict, Field

from advice_gym.algorithms.common.buffer import Batch
from advice_gym.algorithms.common.config import AdviceConfig, AgentConfig
from advice_gym.algorithms.td3 import TD3, soft_choice
from advice_gym.guided_env import GuidedEnv

__all__ = [
    "LEAP",
    "LEAV",
    "LEAOptions",
    "LEAPOptions",
    "LEAVOptions",
    "best_candidates",
    "lea_act",
    "mask_invalid",
    "select_advice",
    "soft_choice",
]


class LEAOptions(BaseModel):
    """What LEA-V and LEA-P share in ``advice.options``.

    Attributes:
        selection_critic: the critic (and the actor giving the student's candidate) that
            scores eq. 5's candidates: ``target``, as the authors' code did, or ``online``, as
            the paper's text says.
    """

    model_config = ConfigDict(extra="forbid", frozen=True)

    selection_critic: Literal["target", "online"] = "target"


class LEAVOptions(LEAOptions):
    """The options of ``lea-v`` (``advice.options``).

    Attributes:
        temperature: ``None``: eq. 5 and eq. 6 take the best candidate (the paper's rule); a
            number: they draw a candidate with probabilities ``softmax(Q / temperature)``, at
            acting and in the Bellman target alike.
        acting_choice: ``critic``: eq. 5 chooses at acting (the paper's rule); ``uniform``: a
            control without the critic's choice, where acting draws the candidate uniformly
            among the valid advice and the student's action (the advisor drawn is followed
            for the commitment, as eq. 5's would be). The Bellman target (eq. 6) and the
            guided policy's evaluation are unchanged.

    Examples:
        >>> LEAVOptions()
        LEAVOptions(selection_critic='target', temperature=None, acting_choice='critic')
    """

    temperature: float | None = Field(None, gt=0.0)
    acting_choice: Literal["critic", "uniform"] = "critic"


class LEAPOptions(LEAOptions):
    """The options of ``lea-p`` (``advice.options``).

    Attributes:
        beta_a: the imitation weight of eq. 2 (0: DDPG's actor loss alone).

    Examples:
        >>> LEAPOptions(beta_a=10).beta_a
        10.0
    """

    beta_a: float = Field(1.0, ge=0.0)


def soft_index(values: np.ndarray, beta: float, rng: np.random.Generator) -> int:
    """One index drawn from ``softmax(beta * values)`` of a vector (``-inf``: never)."""
    logits = beta * (values - values.max())
    weights = np.exp(logits)
    return int(rng.choice(len(values), p=weights / weights.sum()))


def mask_invalid(values: torch.Tensor, valid: torch.Tensor) -> torch.Tensor:
    """``-inf`` for masked advisors; ``values`` is ``(..., B, K + 1)``, the student last."""
    mask = torch.cat([valid, torch.ones_like(valid[..., :1])], dim=-1)
    return values.masked_fill(~mask, -torch.inf)


def best_candidates(
    agent: TD3,
    obs: torch.Tensor,
    advice: torch.Tensor,
    valid: torch.Tensor,
    student: torch.Tensor,
    which: str,
) -> tuple[torch.Tensor, torch.Tensor]:
    """Argmax over ``advice (..., B, K, A) | {student (..., B, A)}`` of ``Q(s, ·)``.

    Returns:
        ``(index, action)``: ``index`` in ``[0, K]`` (``K`` is the student), ``action
        (..., B, A)``.
    """
    candidates = torch.cat([advice, student[..., None, :]], dim=-2)
    values = mask_invalid(agent.candidate_values(obs, candidates, which), valid)
    index = values.argmax(dim=-1)
    return index, torch.take_along_dim(candidates, index[..., None, None], dim=-2)[..., 0, :]


def select_advice(
    agent: TD3,
    obs: np.ndarray,
    advice: np.ndarray,
    valid: np.ndarray,
    student_action: np.ndarray,
    which: str,
    rng: np.random.Generator | None = None,
    temperature: float | None = None,
) -> int:
    """Eq. 5 at one state: the index of the best candidate (``K`` = the student's action), or
    with ``temperature`` one drawn from ``softmax(Q / temperature)`` with ``rng``.

    The values are `best_candidates`' (the same critic call on the same rows), computed with
    fewer tensor operations: acting evaluates one state at a time, where each one counts.
    """
    k = advice.shape[0]
    candidates = np.concatenate(
        [np.reshape(advice, (k, -1)), np.reshape(student_action, (1, -1))]
    ).astype(np.float32, copy=False)
    states = np.repeat(np.reshape(obs, (1, -1)).astype(np.float32, copy=False), k + 1, axis=0)
    values = agent.first_critic_values(states, candidates, which)
    values[:k][~np.asarray(valid, dtype=bool)] = -np.inf
    if temperature is not None and rng is not None:
        return soft_index(values, 1.0 / temperature, rng)
    return int(np.argmax(values))


def lea_act(
    agent: TD3,
    obs: np.ndarray,
    info: dict[str, Any],
    guided: GuidedEnv[Any, Any] | None,
    rng: np.random.Generator,
    advice: AdviceConfig,
) -> np.ndarray:
    """LEA's acting rule: with probability ``reuse_prob``, eq. 5 picks among the advice and the
    student's own action; when an advisor wins, commit to it for ``C`` steps.

    The critic (and the actor giving the student's candidate) is the one its options name
    (`LEAOptions.selection_critic`). Otherwise, and when the student's action wins, the student
    acts with its exploration noise.
    """
    if guided is not None and rng.random() < advice.reuse_prob:
        options = getattr(agent, "options", None)
        if isinstance(options, LEAVOptions) and options.acting_choice == "uniform":
            offered = np.flatnonzero(np.append(np.asarray(info["advice_valid"], bool), True))
            best = int(rng.choice(offered))  # the last index is the student
        else:
            which = options.selection_critic if isinstance(options, LEAOptions) else "target"
            student = agent.policy_mean(obs, which)
            temperature = options.temperature if isinstance(options, LEAVOptions) else None
            best = select_advice(
                agent, obs, info["advice"], info["advice_valid"], student, which, rng, temperature
            )
        if best < guided.num_advisors:
            guided.commit(best, steps=advice.commitment)
            return np.zeros_like(info["advice"][0])  # the wrapper executes the advisor's action
    return agent.act(obs, rng)


class LEAV(TD3):
    """LEA-V: the Bellman target maximises over the stored next-state advice (eq. 6).

    Args:
        obs_size: as `TD3`.
        action_space: as `TD3`.
        config: as `TD3`.
        device: as `TD3`.
        options: `LEAVOptions` (the paper's rule by default).
    """

    def __init__(
        self,
        obs_size: int,
        action_space: spaces.Box,
        config: AgentConfig,
        device: str = "cpu",
        *,
        options: LEAVOptions | None = None,
    ) -> None:
        super().__init__(obs_size, action_space, config, device)
        self.options = options or LEAVOptions()

    def choice_beta(self) -> float | None:
        """``None`` for the best candidate, else the inverse temperature of the draw."""
        t = self.options.temperature
        return None if t is None else 1.0 / t

    def next_state_value(self, batch: Batch, next_obs: torch.Tensor) -> torch.Tensor:
        """``max over advice(s') | {mu'(s')}`` of ``min_i Q'_i(s', a)`` (or the value of a
        candidate drawn from ``softmax(beta Q)``, with a temperature)."""
        if batch.next_advice is None or batch.next_advice_valid is None:
            raise ValueError(
                f"{type(self).__name__} needs the next-state advice stored with each transition"
            )
        student = self.target_action(next_obs)
        advice = self.tensor(batch.next_advice)
        candidates = torch.cat([advice, student[..., None, :]], dim=-2)
        values = self.candidate_values(next_obs, candidates, "target", twin_min=True)
        valid = torch.as_tensor(batch.next_advice_valid, device=self.device)
        values = mask_invalid(values, valid)
        beta = self.choice_beta()
        if beta is None:
            return values.max(dim=-1).values
        chosen = self.draw_index(values, beta)
        return values.gather(-1, chosen[..., None])[..., 0]


class LEAP(TD3):
    """LEA-P: DDPG's actor loss plus ``beta_A`` times the imitation of the best advice (eq. 2).

    Args:
        obs_size: as `TD3`.
        action_space: as `TD3`.
        config: as `TD3`.
        device: as `TD3`.
        options: `LEAPOptions`: the imitation weight ``beta_a``, and the critic that picks
            ``a*`` (``selection_critic``).
    """

    def __init__(
        self,
        obs_size: int,
        action_space: spaces.Box,
        config: AgentConfig,
        device: str = "cpu",
        *,
        options: LEAPOptions | None = None,
    ) -> None:
        super().__init__(obs_size, action_space, config, device)
        self.options = options or LEAPOptions()
        self.beta_a = self.options.beta_a
        self.selection_critic = self.options.selection_critic

    def imitation_loss(self, batch: Batch, obs: torch.Tensor, mu: torch.Tensor) -> torch.Tensor:
        """``mean_i ||mu(s_i) - a*_i||^2`` (the per-sample squared norm, then the mean)."""
        if batch.advice is None or batch.advice_valid is None:
            raise ValueError("LEA-P needs the advice at s stored with each transition")
        _, best = best_candidates(
            self,
            obs,
            self.tensor(batch.advice),
            torch.as_tensor(batch.advice_valid, device=self.device),
            mu.detach(),
            self.selection_critic,
        )
        return ((mu - best) ** 2).sum(dim=-1).mean(dim=-1)

    def actor_loss(
        self, batch: Batch, obs: torch.Tensor
    ) -> tuple[torch.Tensor, dict[str, torch.Tensor]]:
        """``-Q_1(s, mu(s)) + beta_A * imitation``, both averaged over the batch."""
        mu = self.actor(obs)
        rl = -self.policy_value(obs, mu).mean(dim=-1)
        imitation = self.imitation_loss(batch, obs, mu)
        return rl + self.beta_a * imitation, {"imitation_loss": imitation}
