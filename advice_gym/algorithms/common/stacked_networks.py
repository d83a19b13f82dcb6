"""Several networks of the same shape, stacked so that one batched matrix product runs them all.

`StackedMLP` holds ``G`` independent copies of an `mlp` (ReLU between layers, optionally a
LayerNorm before each ReLU and a tanh at the end) as parameters with a leading group
dimension, and evaluates them with ``torch.baddbmm``: one kernel per layer for all the
groups, where separate networks would call one per layer and group. Gradients, optimiser
steps and Polyak averaging of a stack act on each group independently, so a stack of ``G``
networks trains as ``G`` separate ones do.

`StackedActor` and `StackedCritic` are the actors and critics of ``S`` seeds with the call
interface of `Actor` and `Critic`, on inputs with a leading seed axis ``(S, B, ...)``: a
learner whose networks are these runs its one update for all the seeds at once. Both are
`SeedStack`s, the base of any such network (A2T's attention actor has one too).
"""

from __future__ import annotations

from collections.abc import Iterator, Sequence
from typing import cast

import torch
from torch import nn
from torch.nn import functional

from advice_gym.algorithms.common.networks import Actor, Critic

__all__ = [
    "Members",
    "SeedStack",
    "StackedActor",
    "StackedCritic",
    "StackedMLP",
    "clip_per_seed",
    "linear_layers",
]

Members = Sequence[int] | Sequence[Sequence[int]]
"""Critic members: one list for every seed, or one list per seed."""


def linear_layers(net: nn.Sequential) -> list[nn.Linear]:
    """The ``nn.Linear`` layers of an `mlp`, in order."""
    return [m for m in net if isinstance(m, nn.Linear)]


def _norms(net: nn.Sequential) -> list[nn.LayerNorm]:
    return [m for m in net if isinstance(m, nn.LayerNorm)]


class StackedMLP(nn.Module):
    """``G`` MLPs of identical layer sizes evaluated together.

    Args:
        nets: the networks to stack (each an `mlp`: linear layers with ReLU between them,
            optionally a LayerNorm before each ReLU and ``nn.Tanh`` at the end); their
            current weights are copied.

    Examples:
        >>> import torch
        >>> from advice_gym.algorithms.common.networks import mlp
        >>> torch.manual_seed(0) and None
        >>> nets = [mlp([3, 8, 2], layer_norm=True) for _ in range(4)]
        >>> stack = StackedMLP(nets)
        >>> x = torch.randn(4, 5, 3)  # a batch of 5 inputs for each of the 4 networks
        >>> y = stack(x)
        >>> y.shape
        torch.Size([4, 5, 2])
        >>> bool(torch.allclose(y[2], nets[2](x[2]), atol=1e-6))  # group 2 is network 2
        True
    """

    def __init__(self, nets: Sequence[nn.Sequential]) -> None:
        super().__init__()
        if not nets:
            raise ValueError("a stack needs at least one network")
        layers = [linear_layers(net) for net in nets]
        shapes = {tuple(tuple(m.weight.shape) for m in net) for net in layers}
        if len(shapes) != 1:
            raise ValueError(f"stacked networks must have the same layer sizes, got {shapes}")
        tanh = {isinstance(net[-1], nn.Tanh) for net in nets}
        if len(tanh) != 1:
            raise ValueError("stacked networks must all end in tanh, or none of them")
        norms = [_norms(net) for net in nets]
        if len({len(n) for n in norms}) != 1 or len(norms[0]) not in (0, len(layers[0]) - 1):
            raise ValueError("stacked networks must all have a LayerNorm per hidden layer, or none")
        self.output_tanh = tanh.pop()
        self.eps = norms[0][0].eps if norms[0] else 0.0
        with torch.no_grad():
            self.weights = nn.ParameterList(
                nn.Parameter(torch.stack([net[i].weight.T for net in layers]).contiguous())
                for i in range(len(layers[0]))
            )  # (G, in, out): x @ W, as nn.Linear's x @ weight.T
            self.biases = nn.ParameterList(
                nn.Parameter(torch.stack([net[i].bias for net in layers])[:, None, :].clone())
                for i in range(len(layers[0]))
            )  # (G, 1, out)
            self.norm_weights = nn.ParameterList(
                nn.Parameter(torch.stack([n[i].weight for n in norms])[:, None, :].clone())
                for i in range(len(norms[0]))
            )
            self.norm_biases = nn.ParameterList(
                nn.Parameter(torch.stack([n[i].bias for n in norms])[:, None, :].clone())
                for i in range(len(norms[0]))
            )

    def forward(self, x: torch.Tensor, groups: torch.Tensor | slice | None = None) -> torch.Tensor:
        """Inputs ``(G, B, in)`` -> outputs ``(G, B, out)``; ``groups`` (indices, or a slice)
        runs those networks only, on inputs ``(len(groups), B, in)``."""

        def pick(parameter: torch.Tensor) -> torch.Tensor:
            if groups is None:
                return parameter
            if isinstance(groups, slice):
                return parameter[groups]
            return parameter.index_select(0, groups)

        last = len(self.weights) - 1
        for i, (weight, bias) in enumerate(zip(self.weights, self.biases, strict=True)):
            x = torch.baddbmm(pick(bias), x, pick(weight))
            if i < last:
                if self.norm_weights:
                    x = functional.layer_norm(x, x.shape[-1:], eps=self.eps)
                    x = torch.addcmul(pick(self.norm_biases[i]), x, pick(self.norm_weights[i]))
                x = torch.relu_(x)  # in place, as the single networks' ReLU
        return torch.tanh(x) if self.output_tanh else x

    def ordered(self) -> list[nn.Parameter]:
        """The stacked parameters in the order of one network's ``parameters()``."""
        out: list[nn.Parameter] = []
        for i in range(len(self.weights)):
            out += [self.weights[i], self.biases[i]]
            if i < len(self.norm_weights):
                out += [self.norm_weights[i], self.norm_biases[i]]
        return out


def unstacked(stacked: torch.Tensor, group: int, single: torch.Tensor) -> torch.Tensor:
    """Group ``group`` of a stacked parameter (or of a tensor laid out like one) in the layout
    of the single network's parameter ``single``: weights transposed, vectors flattened."""
    part = stacked[group]
    return part.T if single.dim() == 2 else part.reshape(single.shape)


def restacked(single: torch.Tensor) -> torch.Tensor:
    """``single`` (a parameter of one network, or a tensor laid out like one) in the layout of
    one group of a stacked parameter: the inverse of `unstacked`."""
    return single.T if single.dim() == 2 else single[None]


def clip_per_seed(params: Sequence[torch.Tensor], max_norm: float, seeds: int) -> None:
    """Clip the gradients of stacked ``params`` seed by seed, as separate runs would clip
    theirs (``clip_grad_norm_``): group ``g`` belongs to seed ``g % seeds``, so a seed's
    several critics are clipped together, as one module."""
    grads = [p.grad for p in params if p.grad is not None]
    if not grads:
        return
    groups = grads[0].shape[0]
    squares = sum(g.reshape(groups, -1).pow(2).sum(dim=1) for g in grads)
    norms = torch.as_tensor(squares).sqrt()  # each group's
    if groups != seeds:  # a seed's members together
        norms = norms.view(groups // seeds, seeds).pow(2).sum(dim=0).sqrt()
    coefficients = (max_norm / (norms + 1e-6)).clamp(max=1.0).repeat(groups // seeds)
    for g in grads:
        g.mul_(coefficients.view(-1, *([1] * (g.dim() - 1))))


class SeedStack(nn.Module):
    """A network of ``S`` seeds stacked on a leading axis: what a stacked learner needs of
    each of its networks besides the single network's call interface.

    Args:
        seeds: how many seeds the stack holds.
    """

    def __init__(self, seeds: int) -> None:
        super().__init__()
        self.seeds = seeds

    def clip_gradients(self, max_norm: float) -> None:
        """Each seed's gradient norm clipped on its own, as separate runs clip theirs."""
        clip_per_seed(list(self.parameters()), max_norm, self.seeds)

    def pairs(
        self, seed: int, single: nn.Module
    ) -> Iterator[tuple[nn.Parameter, int, torch.Tensor]]:
        """``(stacked parameter, group, single parameter)`` for seed ``seed`` and the single
        network ``single``, in the order of ``single.parameters()``."""
        raise NotImplementedError


class StackedActor(SeedStack):
    """The actors of ``S`` seeds: `Actor`'s interface on observations ``(S, B, O)``.

    Args:
        actors: one `Actor` per seed, of the same sizes and action bounds.
    """

    def __init__(self, actors: Sequence[Actor]) -> None:
        super().__init__(len(actors))
        self.net = StackedMLP([a.net for a in actors])
        self.register_buffer("action_scale", cast(torch.Tensor, actors[0].action_scale).clone())
        self.register_buffer("action_bias", cast(torch.Tensor, actors[0].action_bias).clone())

    def forward(self, obs: torch.Tensor) -> torch.Tensor:
        """Every seed's action for its batch, within the action bounds: ``(S, B, A)``."""
        return self.net(obs) * self.action_scale + self.action_bias

    def act(self, obs: torch.Tensor) -> torch.Tensor:
        """`forward` without gradients."""
        with torch.no_grad():
            return self(obs)

    def pairs(
        self, seed: int, single: nn.Module
    ) -> Iterator[tuple[nn.Parameter, int, torch.Tensor]]:
        """``(stacked parameter, group, single parameter)`` for seed ``seed`` and its
        `Actor` ``single``, in the order of ``single.parameters()``."""
        actor = cast(Actor, single)
        for stacked, parameter in zip(self.net.ordered(), actor.net.parameters(), strict=True):
            yield stacked, seed, parameter


class StackedCritic(SeedStack):
    """The critics of ``S`` seeds, ``n`` members each: `Critic`'s interface on inputs
    ``(S, B, ...)``, values ``(members, S, B)``.

    Group ``c * S + s`` of the stacked networks is member ``c`` of seed ``s``.

    Args:
        critics: one `Critic` per seed, of the same sizes and members.
    """

    def __init__(self, critics: Sequence[Critic]) -> None:
        super().__init__(len(critics))
        self.n = len(critics[0].q)
        nets = [cast(nn.Sequential, c.q[i]) for i in range(self.n) for c in critics]
        self.net = StackedMLP(nets)

    def _groups(self, members: Members) -> tuple[int, torch.Tensor | slice]:
        per_seed = [list(members)] * self.seeds if isinstance(members[0], int) else members
        chosen = [list(cast(Sequence[int], m)) for m in per_seed]
        count = len(chosen[0])
        groups = [chosen[s][k] * self.seeds + s for k in range(count) for s in range(self.seeds)]
        if groups == list(range(groups[0], groups[0] + len(groups))):  # a run: a view
            return count, slice(groups[0], groups[0] + len(groups))
        return count, torch.as_tensor(groups, device=self.net.weights[0].device)

    def forward(
        self, obs: torch.Tensor, action: torch.Tensor, members: Members | None = None
    ) -> torch.Tensor:
        """``(n, S, B)`` values (of the listed ``members`` only, in their order; a list per
        seed when the seeds' members differ)."""
        x = torch.cat([obs, action], dim=-1)
        if members is None or list(members) == list(range(self.n)):  # every member, in order
            out = self.net(x.repeat(self.n, 1, 1))
            return out.view(self.n, self.seeds, -1)
        count, groups = self._groups(members)
        return self.net(x.repeat(count, 1, 1), groups).view(count, self.seeds, -1)

    def values(
        self, obs: torch.Tensor, action: torch.Tensor, members: Members | None = None
    ) -> torch.Tensor:
        """`forward` without gradients."""
        with torch.no_grad():
            return self(obs, action, members)

    def pairs(
        self, seed: int, single: nn.Module
    ) -> Iterator[tuple[nn.Parameter, int, torch.Tensor]]:
        """``(stacked parameter, group, single parameter)`` for seed ``seed`` and its
        `Critic` ``single`` (a seed's members clipped together, as one module), in the order
        of ``single.parameters()``."""
        for c, member in enumerate(cast(Critic, single).q):
            for stacked, parameter in zip(self.net.ordered(), member.parameters(), strict=True):
                yield stacked, c * self.seeds + seed, parameter
