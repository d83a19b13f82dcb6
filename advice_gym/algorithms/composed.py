"""Baselines whose policy is built from the advice: RPL (a residual on one advisor) and A2T
(attention over the advisors and a base network).

Both are DDPG/TD3 on a composed policy ``pi(s) = f(s, advice(s))``: the critic learns
``Q(s, a)`` of the executed action, the actor's gradient flows through ``f`` into the learned
parts, and the advisors stay frozen. Training reads the advice at ``s`` and ``s'`` stored with
each transition (``info["advice"]`` of the `GuidedEnv`); acting and
evaluation evaluate the advisors with the same
`AdvisorLibrary` mapping as the wrapper, so the policy is
the same function everywhere. The student cannot be saved as a standalone advisor: it needs
its advisors.

* **RPL** (Silver et al. 2018, "Residual Policy Learning"; also ``rl/rpl.py`` of the LEA
  authors): ``pi(s) = clip(base(s) + r(s))``, the residual ``r`` a tanh MLP scaled to the
  half range whose last layer starts at zero, so that training starts at the base policy.
* **A2T** (Rajendran et al. 2017, "Attend, Adapt and Transfer"): ``pi(s) = sum_i w_i(s) a_i``
  over the ``K`` advisors' actions and a learned base network's, ``w = softmax(attention(s))``.
  The choices the paper leaves open are listed in the docs' "Open details" page.
"""

from __future__ import annotations

from collections.abc import Iterator, Sequence
from typing import Any, cast

import numpy as np
import torch
from gymnasium import spaces
from numpy.typing import NDArray
from torch import nn

from advice_gym.advisors.base import Advisor
from advice_gym.advisors.library import AdvisorLibrary
from advice_gym.advisors.mlp import MLPAdvisor
from advice_gym.algorithms.common.buffer import Batch
from advice_gym.algorithms.common.config import AgentConfig
from advice_gym.algorithms.common.networks import Actor, mlp
from advice_gym.algorithms.common.stacked_networks import (
    SeedStack,
    StackedActor,
    StackedMLP,
    linear_layers,
)
from advice_gym.algorithms.td3 import TD3

__all__ = ["A2T", "RPL", "ComposedPolicy", "StackedAttentionActor", "composed_act"]


def composed_act(
    agent: TD3,
    obs: NDArray[Any],
    info: dict[str, Any],
    guided: Any,
    rng: np.random.Generator,
    advice: Any,
) -> NDArray[np.float32]:
    """The acting rule of RPL and A2T: the composed policy on the advice in ``info``."""
    if not isinstance(agent, ComposedPolicy):
        raise TypeError(f"composed_act needs a ComposedPolicy learner, got {type(agent).__name__}")
    return agent.act(obs, rng, info["advice"], info["advice_valid"])


class ComposedPolicy(TD3):
    """TD3/DDPG on a policy that composes the advice; subclasses define `policy`.

    Args:
        obs_size, action_space, config, device: as `TD3`.
        advisors: the frozen advisor library (without a random advisor).
    """

    def __init__(
        self,
        obs_size: int,
        action_space: spaces.Box,
        config: AgentConfig,
        device: str = "cpu",
        *,
        advisors: Sequence[Advisor],
    ) -> None:
        self.library = AdvisorLibrary(advisors, action_space)
        self.names = self.library.names
        super().__init__(obs_size, action_space, config, device)

    def policy(
        self, obs: torch.Tensor, advice: torch.Tensor, valid: torch.Tensor, *, target: bool = False
    ) -> tuple[torch.Tensor, dict[str, torch.Tensor]]:
        """The composed action for ``obs (B, O)`` and ``advice (B, K, A)``, and diagnostics."""
        raise NotImplementedError

    def student_advisor(self, name: str) -> MLPAdvisor | None:
        """``None``: the policy needs its advisors."""
        return None

    @torch.no_grad()
    def act(
        self,
        obs: NDArray[Any],
        rng: np.random.Generator | None = None,
        advice: NDArray[np.float32] | None = None,
        valid: NDArray[np.bool_] | None = None,
    ) -> NDArray[np.float32]:
        """``pi(s)``, plus exploration noise with ``rng``.

        ``advice (K, A)`` and ``valid (K,)`` are the GuidedEnv's for ``obs`` when given;
        otherwise (evaluation) the advisors are evaluated here.
        """
        if advice is None or valid is None:
            batch, mask = self.library(np.asarray(obs, dtype=np.float32).reshape(1, -1))
            advice, valid = batch[0], mask[0]
        action, _ = self.policy(
            self.tensor(obs).reshape(1, -1),
            self.tensor(advice)[None],
            torch.as_tensor(valid, device=self.device)[None],
        )
        out = action[0].cpu().numpy()
        if rng is not None and self.config.exploration_noise > 0:
            noise = rng.normal(0.0, self.config.exploration_noise, self.act_size)
            out = out + noise.astype(np.float32) * (self.high - self.low) / 2
        return np.clip(out, self.low, self.high).astype(np.float32)

    def _stored(self, batch: Batch, at_next: bool) -> tuple[torch.Tensor, torch.Tensor]:
        advice = batch.next_advice if at_next else batch.advice
        valid = batch.next_advice_valid if at_next else batch.advice_valid
        if advice is None or valid is None:
            raise ValueError(f"{type(self).__name__} needs the advice at s and s' in the buffer")
        return self.tensor(advice), torch.as_tensor(valid, device=self.device)

    def next_state_value(self, batch: Batch, next_obs: torch.Tensor) -> torch.Tensor:
        """``min_i Q'_i(s', pi'(s'))`` with the stored next-state advice."""
        advice, valid = self._stored(batch, at_next=True)
        action, _ = self.policy(next_obs, advice, valid, target=True)
        smoothed = self.smoothed(action)
        return self.critic_target(next_obs, smoothed, self._members).min(dim=0).values

    def actor_loss(
        self, batch: Batch, obs: torch.Tensor
    ) -> tuple[torch.Tensor, dict[str, torch.Tensor]]:
        """``-Q_1(s, pi(s))``, the gradient flowing through the composition."""
        advice, valid = self._stored(batch, at_next=False)
        action, diagnostics = self.policy(obs, advice, valid)
        return -self.policy_value(obs, action).mean(dim=-1), diagnostics


class ResidualActor(Actor):
    """``r(s) = tanh(MLP(s)) * half_range``, its last layer initialised to zero: an `Actor`
    whose bounds are centred on zero (so it stacks as one, `StackedActor`)."""

    def __init__(self, obs_size: int, action_space: spaces.Box, hidden: Sequence[int]) -> None:
        super().__init__(obs_size, action_space, hidden)
        last = linear_layers(self.net)[-1]
        nn.init.zeros_(last.weight)
        nn.init.zeros_(last.bias)
        cast(torch.Tensor, self.action_bias).zero_()

    def _load_from_state_dict(self, state: dict[str, Any], prefix: str, *args: Any) -> None:
        old = state.pop(prefix + "half_range", None)  # checkpoints of earlier versions
        if old is not None:
            state[prefix + "action_scale"], state[prefix + "action_bias"] = old, old * 0
        super()._load_from_state_dict(state, prefix, *args)


class RPL(ComposedPolicy):
    """Residual policy learning on one base advisor: ``pi(s) = clip(base(s) + r(s))``."""

    def make_actor(self, obs_size: int, action_space: spaces.Box) -> nn.Module:
        """The residual network, starting at zero."""
        return ResidualActor(obs_size, action_space, self.config.hidden_sizes)

    def policy(
        self, obs: torch.Tensor, advice: torch.Tensor, valid: torch.Tensor, *, target: bool = False
    ) -> tuple[torch.Tensor, dict[str, torch.Tensor]]:
        """The base advisor's action plus the residual, clipped to the bounds."""
        residual = (self.actor_target if target else self.actor)(obs)
        action = torch.max(torch.min(advice[..., 0, :] + residual, self._high_t), self._low_t)
        return action, {"residual_norm": residual.norm(dim=-1).mean(dim=-1)}


class AttentionActor(nn.Module):
    """A2T's learned parts: attention logits over ``K + 1`` sources and a base policy."""

    def __init__(
        self, obs_size: int, action_space: spaces.Box, hidden: Sequence[int], num_advisors: int
    ) -> None:
        super().__init__()
        self.attention = mlp([obs_size, *hidden, num_advisors + 1])
        last = linear_layers(self.attention)[-1]
        nn.init.zeros_(last.weight)  # uniform attention at the start
        nn.init.zeros_(last.bias)
        self.base = Actor(obs_size, action_space, hidden)

    def forward(
        self, obs: torch.Tensor, advice: torch.Tensor, valid: torch.Tensor
    ) -> tuple[torch.Tensor, torch.Tensor]:
        """``(action, weights)``: the weighted sum over the advice and the base's action."""
        return attend(self.attention(obs), self.base(obs), advice, valid)


def attend(
    logits: torch.Tensor, base: torch.Tensor, advice: torch.Tensor, valid: torch.Tensor
) -> tuple[torch.Tensor, torch.Tensor]:
    """A2T's composition, on any leading axes: ``logits (..., K + 1)``, the base's action
    ``(..., A)``, ``advice (..., K, A)`` and ``valid (..., K)`` -> ``(action, weights)``."""
    mask = torch.cat([valid, torch.ones_like(valid[..., :1])], dim=-1)
    weights = torch.softmax(logits.masked_fill(~mask, -torch.inf), dim=-1)
    sources = torch.cat([advice, base[..., None, :]], dim=-2)
    return (weights[..., None] * sources).sum(dim=-2), weights


class StackedAttentionActor(SeedStack):
    """The `AttentionActor` of ``S`` seeds: its interface on inputs ``(S, B, ...)``.

    Args:
        actors: one `AttentionActor` per seed, of the same sizes.
    """

    def __init__(self, actors: Sequence[AttentionActor]) -> None:
        super().__init__(len(actors))
        self.attention = StackedMLP([a.attention for a in actors])
        self.base = StackedActor([a.base for a in actors])

    def forward(
        self, obs: torch.Tensor, advice: torch.Tensor, valid: torch.Tensor
    ) -> tuple[torch.Tensor, torch.Tensor]:
        """Every seed's ``(action, weights)`` for its batch."""
        return attend(self.attention(obs), self.base(obs), advice, valid)

    def pairs(
        self, seed: int, actor: nn.Module
    ) -> Iterator[tuple[nn.Parameter, int, torch.Tensor]]:
        """``(stacked parameter, group, single parameter)`` in ``actor.parameters()``'s order."""
        single = cast(AttentionActor, actor)
        for stacked, parameter in zip(
            self.attention.ordered(), single.attention.parameters(), strict=True
        ):
            yield stacked, seed, parameter
        yield from self.base.pairs(seed, single.base)


class A2T(ComposedPolicy):
    """Attend, adapt and transfer: a softmax attention over the advisors and a base network."""

    def make_actor(self, obs_size: int, action_space: spaces.Box) -> nn.Module:
        """The attention network and the base network, trained together."""
        return AttentionActor(obs_size, action_space, self.config.hidden_sizes, len(self.names))

    def stack_actors(self, actors: Sequence[nn.Module]) -> nn.Module:
        """The seeds' attention and base networks, stacked."""
        return StackedAttentionActor(cast(Sequence[AttentionActor], actors))

    def policy(
        self, obs: torch.Tensor, advice: torch.Tensor, valid: torch.Tensor, *, target: bool = False
    ) -> tuple[torch.Tensor, dict[str, torch.Tensor]]:
        """The attention-weighted action; diagnostics: the mean weight of each source."""
        action, weights = (self.actor_target if target else self.actor)(obs, advice, valid)
        means = weights.mean(dim=-2)  # over the batch (of each seed)
        sources = [*self.names, "base"]
        diagnostics = {f"attention_{n}": means[..., k] for k, n in enumerate(sources)}
        return action, diagnostics
