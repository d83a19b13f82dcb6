"""Several seeds of DDPG or TD3 trained in one process, their networks stacked.

`StackedTD3` takes ``S`` ordinary `TD3` learners (built, and so initialised, exactly as a
single run would build them) and trains them together: the ``S`` actors form one
`StackedMLP`, the ``S x n`` critics another, and one update runs every seed's critic and
actor step with one batched matrix product per layer. The losses of the seeds are summed,
so each seed's gradients are its own, and Adam, gradient clipping and Polyak averaging act
on each seed separately. Each seed keeps its own replay buffer and random streams (numpy's
for acting and sampling, a torch generator for TD3's target noise). The batched kernels
round differently from the unbatched ones in the last bits, so a stacked seed follows its
single-process run closely at first and within seed noise after.

What a stack saves is the fixed cost of each kernel call, which dominates one update of
256 x 256 networks at batch 256 on a CPU: see ``benchmarks/stacked_seeds.py``.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any, cast

import numpy as np
import torch

from advice_gym.algorithms.common.buffer import Batch
from advice_gym.algorithms.common.networks import Actor, Critic
from advice_gym.algorithms.common.stacked_networks import StackedMLP, linear_layers
from advice_gym.algorithms.td3 import TD3, check_finite, make_optimizer, polyak, smoothed_action

__all__ = ["StackedTD3"]


class StackedTD3:
    """``S`` independent DDPG/TD3 learners updated together.

    Args:
        agents: one plain `TD3` per seed, with the same configuration (their weights and
            optimiser states are copied in; `copy_into` writes a seed's back).
        generators: one torch generator per seed, for TD3's target smoothing noise (a
            single run draws it from torch's global generator after building its networks).

    Examples:
        >>> import gymnasium as gym
        >>> from advice_gym.algorithms import AgentConfig
        >>> space = gym.make("Pendulum-v1").action_space
        >>> config = AgentConfig(algorithm="td3", hidden_sizes=(16,))
        >>> agents = [TD3(3, space, config) for _ in range(4)]
        >>> stack = StackedTD3(agents, [torch.Generator().manual_seed(s) for s in range(4)])
        >>> stack.seeds, stack.mean_actions(np.zeros((4, 3), np.float32)).shape
        (4, (4, 1))
    """

    def __init__(self, agents: Sequence[TD3], generators: Sequence[torch.Generator]) -> None:
        if not agents or len(agents) != len(generators):
            raise ValueError("a stack needs one generator per learner, and at least one")
        first = agents[0]
        for agent in agents:
            if type(agent) is not TD3 or not isinstance(agent.actor, Actor):
                raise ValueError(
                    f"only plain DDPG/TD3 learners can be stacked, not {type(agent).__name__}"
                )
            if agent.config != first.config:
                raise ValueError("stacked learners must share one configuration")
        self.config = config = first.config
        self.seeds, self.n_critics = len(agents), config.n_critics
        self.device = first.device
        self.generators = list(generators)
        self.act_size = first.act_size
        actor = cast(Actor, first.actor)
        self.scale = cast(torch.Tensor, actor.action_scale).to(self.device)
        self.bias = cast(torch.Tensor, actor.action_bias).to(self.device)
        self._low, self._high = first._low_t, first._high_t
        self.actor = StackedMLP([_actor_net(a, "actor") for a in agents]).to(self.device)
        self.actor_target = StackedMLP([_actor_net(a, "actor_target") for a in agents])
        self.actor_target.to(self.device)
        self.actor_target.requires_grad_(False)
        self.critic = StackedMLP(self._critic_nets(agents, "critic")).to(self.device)
        self.critic_target = StackedMLP(self._critic_nets(agents, "critic_target"))
        self.critic_target.to(self.device).requires_grad_(False)
        self.actor_optimizer = make_optimizer(self.actor.parameters(), config, config.actor_lr)
        self.critic_optimizer = make_optimizer(self.critic.parameters(), config, config.critic_lr)
        self.updates = first.updates
        self._params = {
            name: list(getattr(self, name).parameters())
            for name in ("actor", "critic", "actor_target", "critic_target")
        }
        for s, agent in enumerate(agents):
            self._load_optimizer_states(s, agent)

    def _critic_nets(self, agents: Sequence[TD3], name: str) -> list[torch.nn.Sequential]:
        """Critic-major order: group ``c * S + s`` is critic ``c`` of seed ``s``."""
        critics = [_critic_nets(a, name) for a in agents]
        return [c[i] for i in range(self.n_critics) for c in critics]

    # ------------------------------------------------------------------ acting
    @torch.no_grad()
    def mean_actions(self, obs: np.ndarray) -> np.ndarray:
        """``mu_s(obs_s)`` of every seed: observations ``(S, O)`` -> actions ``(S, A)``."""
        x = torch.as_tensor(np.asarray(obs, dtype=np.float32), device=self.device)[:, None, :]
        return (self.actor(x)[:, 0] * self.scale + self.bias).cpu().numpy()

    # ------------------------------------------------------------------ one update
    def _values(self, net: StackedMLP, obs: torch.Tensor, action: torch.Tensor) -> torch.Tensor:
        """``(n, S, B)`` values of every critic of every seed."""
        x = torch.cat([obs, action], dim=-1)
        return net(x.repeat(self.n_critics, 1, 1)).view(self.n_critics, self.seeds, -1)

    def _target_noise(self, shape: torch.Size) -> torch.Tensor:
        return torch.stack(
            [torch.randn(shape[1:], generator=g, device=self.device) for g in self.generators]
        )

    def update(self, batches: Sequence[Batch]) -> list[dict[str, float]]:
        """One update of every seed, ``batches[s]`` sampled from seed ``s``'s buffer."""
        cfg = self.config

        def stacked(field: str) -> torch.Tensor:
            arrays = np.stack([getattr(b, field) for b in batches])
            return torch.as_tensor(arrays, device=self.device)

        obs, actions, next_obs = stacked("obs"), stacked("actions"), stacked("next_obs")
        rewards, terminated = stacked("rewards"), stacked("terminated")
        with torch.no_grad():
            next_action = self.actor_target(next_obs) * self.scale + self.bias
            if cfg.target_policy_noise > 0:
                noise = self._target_noise(next_action.shape)
                next_action = smoothed_action(
                    next_action, noise, cfg, self.scale, self._low, self._high
                )
            next_value = self._values(self.critic_target, next_obs, next_action)
            target = rewards + cfg.gamma * (1.0 - terminated) * next_value.min(dim=0).values
        q = self._values(self.critic, obs, actions)
        critic_losses = ((q - target[None]) ** 2).mean(dim=2).sum(dim=0)  # (S,)
        self.critic_optimizer.zero_grad(set_to_none=True)
        critic_losses.sum().backward()
        self._clip_gradients("critic")
        self.critic_optimizer.step()
        reported = {"critic_loss": critic_losses.detach(), "q_mean": q[0].detach().mean(dim=1)}

        self.updates += 1
        if self.updates % cfg.policy_delay == 0:
            self.critic.requires_grad_(False)
            try:
                action = self.actor(obs) * self.scale + self.bias
                first = torch.cat([obs, action], dim=-1)
                actor_losses = -self.critic(first, groups=self.seeds)[..., 0].mean(dim=1)
                self.actor_optimizer.zero_grad(set_to_none=True)
                actor_losses.sum().backward()
            finally:
                self.critic.requires_grad_(True)
            self._clip_gradients("actor")
            self.actor_optimizer.step()
            reported["actor_loss"] = actor_losses.detach()
            polyak(self._params["actor_target"], self._params["actor"], cfg.tau)
            polyak(self._params["critic_target"], self._params["critic"], cfg.tau)
        columns = {name: values.cpu().tolist() for name, values in reported.items()}
        metrics = [{name: columns[name][s] for name in columns} for s in range(self.seeds)]
        for s, row in enumerate(metrics):
            check_finite(row, self.updates, f" of stacked seed {s}")
        return metrics

    def _clip_gradients(self, name: str) -> None:
        """Each seed's gradient norm clipped on its own, as separate runs would."""
        if self.config.max_grad_norm is None:
            return
        params = [p for p in self._params[name] if p.grad is not None]
        groups = params[0].shape[0]
        squares = sum(p.grad.reshape(groups, -1).pow(2).sum(dim=1) for p in params)  # type: ignore[union-attr]
        norms = torch.as_tensor(squares).sqrt()
        if name == "critic":  # a seed's critics are clipped together, as one module
            norms = norms.view(self.n_critics, self.seeds).pow(2).sum(0).sqrt()
            norms = norms.repeat(self.n_critics)
        coefficients = (self.config.max_grad_norm / (norms + 1e-6)).clamp(max=1.0)
        for p in params:
            p.grad.mul_(coefficients.view(-1, *([1] * (p.dim() - 1))))  # type: ignore[union-attr]

    # ------------------------------------------------------------------ to and from one seed
    def _pairs(self, seed: int) -> list[tuple[str, torch.nn.Parameter, int]]:
        """``(stack name, stacked parameter, group)`` for each parameter of seed ``seed``'s
        actor, then critic, in the order of a single learner's optimisers."""
        pairs: list[tuple[str, torch.nn.Parameter, int]] = []
        for name, groups in (("actor", [seed]), ("critic", self._critic_groups(seed))):
            stack: StackedMLP = getattr(self, name)
            for group in groups:
                for weight, bias in zip(stack.weights, stack.biases, strict=True):
                    pairs += [(name, weight, group), (name, bias, group)]
        return pairs

    def _critic_groups(self, seed: int) -> list[int]:
        return [c * self.seeds + seed for c in range(self.n_critics)]

    @torch.no_grad()
    def copy_into(self, seed: int, agent: TD3) -> None:
        """Write seed ``seed``'s networks, targets, optimiser states and update count into
        ``agent`` (a learner of the same configuration): it then continues as the seed."""
        self.actor.copy_into(seed, _actor_net(agent, "actor"))
        self.actor_target.copy_into(seed, _actor_net(agent, "actor_target"))
        critics, targets = _critic_nets(agent, "critic"), _critic_nets(agent, "critic_target")
        for c, group in enumerate(self._critic_groups(seed)):
            self.critic.copy_into(group, critics[c])
            self.critic_target.copy_into(group, targets[c])
        agent.updates = self.updates
        singles = _parameters(agent)
        for (name, stacked, group), single in zip(self._pairs(seed), singles, strict=True):
            optimizer = getattr(self, f"{name}_optimizer")
            state = optimizer.state.get(stacked)
            target = getattr(agent, f"{name}_optimizer")
            if state:
                target.state[single] = {
                    key: _unstack(value, group, single) for key, value in state.items()
                }

    @torch.no_grad()
    def _load_optimizer_states(self, seed: int, agent: TD3) -> None:
        singles = _parameters(agent)
        for (name, stacked, group), single in zip(self._pairs(seed), singles, strict=True):
            source = getattr(agent, f"{name}_optimizer").state.get(single)
            if not source:
                continue
            state = getattr(self, f"{name}_optimizer").state.setdefault(stacked, {})
            for key, value in source.items():
                if torch.is_tensor(value) and value.dim() > 0:
                    state.setdefault(key, torch.zeros_like(stacked))
                    state[key][group].copy_(value.T if value.dim() == 2 else value[None])
                else:
                    state[key] = value.clone() if torch.is_tensor(value) else value


def _actor_net(agent: TD3, name: str) -> torch.nn.Sequential:
    return cast(Actor, getattr(agent, name)).net


def _critic_nets(agent: TD3, name: str) -> list[torch.nn.Sequential]:
    return [cast(torch.nn.Sequential, q) for q in cast(Critic, getattr(agent, name)).q]


def _parameters(agent: TD3) -> list[torch.Tensor]:
    """The agent's actor then critic parameters, in the order of their optimisers."""
    nets = [_actor_net(agent, "actor"), *_critic_nets(agent, "critic")]
    return [p for net in nets for m in linear_layers(net) for p in (m.weight, m.bias)]


def _unstack(value: Any, group: int, single: torch.Tensor) -> Any:
    """One group's slice of a stacked optimiser state, in the single parameter's layout."""
    if torch.is_tensor(value) and value.dim() > 0:
        part = value[group]
        part = part.T if single.dim() == 2 else part.reshape(single.shape)
        return part.clone(memory_format=torch.contiguous_format)  # fused Adam needs it dense
    return value.clone() if torch.is_tensor(value) else value
