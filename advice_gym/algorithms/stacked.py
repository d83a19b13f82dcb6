"""Several seeds of one learner trained in one process, their networks stacked.

`StackedTD3` takes ``S`` learners of one class and configuration (built, and so initialised,
exactly as single runs would build them) and trains them together. It makes one learner of
that class whose networks are the seeds' stacked ones (`StackedActor`, `StackedCritic`: the
``S`` actors form one stack, the ``S x n`` critics another) and whose random draws come from
each seed's own stream, and runs that learner's ordinary `TD3.update_seeds` on the seeds'
batches stacked ``(S, B, ...)``. So every method's equations (TD3's target, LEA-V's maximum
over the next-state advice, LEA-P's imitation, IBRL's pessimistic ensemble, RPL's and A2T's
composed policies) exist once, for one seed or many. The losses of the seeds are summed, so
each seed's gradients are its own, and Adam, gradient clipping and Polyak averaging act on
each seed separately. Each seed keeps its own replay buffer and random streams. The batched
kernels round differently from the unbatched ones in the last bits, so a stacked seed follows
its single-process run closely at first and within seed noise after.

What a stack saves is the fixed cost of each kernel call, which dominates one update of
256 x 256 networks at batch 256 on a CPU: see ``benchmarks/stacked_seeds.py``.
"""

from __future__ import annotations

import copy
import dataclasses
from collections.abc import Iterator, Sequence
from typing import Any, cast

import numpy as np
import torch

from advice_gym.algorithms.common.buffer import Batch
from advice_gym.algorithms.common.stacked_networks import (
    SeedStack,
    StackedActor,
    StackedCritic,
    restacked,
    unstacked,
)
from advice_gym.algorithms.td3 import TD3, check_finite, make_optimizer

__all__ = ["StackedTD3", "stack_batches"]

_NETWORKS = ("actor", "critic", "actor_target", "critic_target")


def stack_batches(batches: Sequence[Batch]) -> Batch:
    """The seeds' batches as one with a leading seed axis (fields absent stay ``None``)."""
    fields: dict[str, Any] = {}
    for field in dataclasses.fields(Batch):
        values = [getattr(b, field.name) for b in batches]
        fields[field.name] = None if values[0] is None else np.stack(values)
    return Batch(**fields)


class StackedTD3:
    """``S`` independent learners of one class updated together.

    Args:
        agents: one learner per seed (`TD3` or a subclass; its `TD3.stack_actors` stacks its
            policy networks), of one class and configuration; their weights, optimiser
            states and update count are copied in (`copy_into` writes a seed's back).
        generators: one torch generator per seed, for the update's random draws (a single run
            draws them from torch's global generator after building its networks).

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
            if type(agent) is not type(first):
                raise ValueError("stacked learners must be of one class")
            if agent.config != first.config:
                raise ValueError("stacked learners must share one configuration")
        self.seeds = len(agents)
        self.learner = learner = copy.copy(first)  # the method's class, options and constants
        for name in _NETWORKS:  # the same call interfaces, on a leading seed axis
            nets = [getattr(a, name) for a in agents]
            stacked = first.stack_actors(nets) if "actor" in name else StackedCritic(nets)
            setattr(learner, name, stacked.to(first.device))
        learner.actor_target.requires_grad_(False)
        learner.critic_target.requires_grad_(False)
        config = first.config
        learner.actor_optimizer = make_optimizer(
            learner.actor.parameters(), config, config.actor_lr
        )
        learner.critic_optimizer = make_optimizer(
            learner.critic.parameters(), config, config.critic_lr
        )
        learner._params = {name: list(getattr(learner, name).parameters()) for name in _NETWORKS}
        learner._numpy_views = {}
        learner.streams = list(generators)
        learner._members = list(first._members)
        for s, agent in enumerate(agents):
            self._load_optimizer_states(s, agent)

    @property
    def updates(self) -> int:
        """The update count, one for all the seeds."""
        return self.learner.updates

    # ------------------------------------------------------------------ acting
    @torch.no_grad()
    def mean_actions(self, obs: np.ndarray) -> np.ndarray:
        """``mu_s(obs_s)`` of every seed: observations ``(S, O)`` -> actions ``(S, A)``."""
        x = self.learner.tensor(obs)[:, None, :]
        return cast(StackedActor, self.learner.actor)(x)[:, 0].cpu().numpy()

    # ------------------------------------------------------------------ one update
    def update(self, batches: Sequence[Batch]) -> list[dict[str, float]]:
        """One update of every seed, ``batches[s]`` sampled from seed ``s``'s buffer."""
        logged = self.learner.update_seeds(stack_batches(batches))
        columns = {name: values.cpu().tolist() for name, values in logged.items()}
        metrics = [{name: columns[name][s] for name in columns} for s in range(self.seeds)]
        for s, row in enumerate(metrics):
            check_finite(row, self.updates, f" of stacked seed {s}")
        return metrics

    # ------------------------------------------------------------------ to and from one seed
    def _pairs(
        self, seed: int, agent: TD3, names: Sequence[str] = _NETWORKS
    ) -> Iterator[tuple[str, torch.nn.Parameter, int, torch.Tensor]]:
        """``(network, stacked parameter, group, the agent's parameter)`` for seed ``seed``, in
        the order of the agent's parameters (and so of its optimisers)."""
        for name in names:
            stacked = cast(SeedStack, getattr(self.learner, name))
            for parameter, group, single in stacked.pairs(seed, getattr(agent, name)):
                yield name, parameter, group, single

    def members(self, seed: int) -> list[int]:
        """The critic members of seed ``seed``'s latest target (IBRL draws them per seed)."""
        members = self.learner._members
        chosen = members[seed] if members and not isinstance(members[0], int) else members
        return list(cast(Sequence[int], chosen))

    @torch.no_grad()
    def share_weights(self, seed: int, agent: TD3) -> None:
        """Make ``agent``'s networks and targets (a learner of the same configuration) views
        of seed ``seed``'s part of the stack: from now on it acts and evaluates with the
        seed's current weights, with nothing copied. Its optimisers keep their own states
        (`copy_into` writes the seed's); a checkpoint of it should clone its tensors, which
        share the whole stack's memory."""
        for _, stacked, group, single in self._pairs(seed, agent):
            single.data = unstacked(stacked, group, single)
        agent._numpy_views.clear()
        self.copy_counters_into(seed, agent)

    def copy_counters_into(self, seed: int, agent: TD3) -> None:
        """The update count and seed ``seed``'s latest target members (IBRL draws them)."""
        agent._members = self.members(seed)
        agent.updates = self.updates

    @torch.no_grad()
    def copy_into(self, seed: int, agent: TD3) -> None:
        """Write seed ``seed``'s networks, targets, counters and optimiser states into
        ``agent`` (a learner of the same configuration): it then continues as the seed."""
        for _, stacked, group, single in self._pairs(seed, agent):
            single.copy_(unstacked(stacked, group, single))
        self.copy_counters_into(seed, agent)
        for name, stacked, group, single in self._pairs(seed, agent, ("actor", "critic")):
            state = getattr(self.learner, f"{name}_optimizer").state.get(stacked)
            if state:
                getattr(agent, f"{name}_optimizer").state[single] = {
                    key: _unstack_state(value, group, single) for key, value in state.items()
                }

    @torch.no_grad()
    def _load_optimizer_states(self, seed: int, agent: TD3) -> None:
        for name, stacked, group, single in self._pairs(seed, agent, ("actor", "critic")):
            source = getattr(agent, f"{name}_optimizer").state.get(single)
            if not source:
                continue
            state = getattr(self.learner, f"{name}_optimizer").state.setdefault(stacked, {})
            for key, value in source.items():
                if torch.is_tensor(value) and value.dim() > 0:
                    state.setdefault(key, torch.zeros_like(stacked))
                    state[key][group].copy_(restacked(value))
                else:
                    state[key] = value.clone() if torch.is_tensor(value) else value


def _unstack_state(value: Any, group: int, single: torch.Tensor) -> Any:
    """One group's slice of a stacked optimiser state, in the single parameter's layout."""
    if torch.is_tensor(value) and value.dim() > 0:
        part = unstacked(value, group, single)
        return part.clone(memory_format=torch.contiguous_format)  # fused Adam needs it dense
    return value.clone() if torch.is_tensor(value) else value
