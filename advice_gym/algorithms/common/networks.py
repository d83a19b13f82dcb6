"""Actor and critic MLPs, and conversions between the torch actor and a numpy advisor."""

from __future__ import annotations

import itertools
from collections.abc import Sequence
from typing import cast

import numpy as np
import torch
from gymnasium import spaces
from torch import nn
from torch.nn import functional

from advice_gym.advisors.mlp import MLPAdvisor

__all__ = ["Actor", "Critic", "mlp", "sequential_call"]


def mlp(
    sizes: Sequence[int], output: nn.Module | None = None, *, layer_norm: bool = False
) -> nn.Sequential:
    """Linear layers of the given sizes with ReLU between them (and ``output`` at the end);
    with ``layer_norm``, a LayerNorm before each ReLU."""
    layers: list[nn.Module] = []
    for i, (a, b) in enumerate(itertools.pairwise(sizes)):
        layers.append(nn.Linear(a, b))
        if i < len(sizes) - 2:
            if layer_norm:
                layers.append(nn.LayerNorm(b))
            layers.append(nn.ReLU(inplace=True))
    if output is not None:
        layers.append(output)
    return nn.Sequential(*layers)


def sequential_call(net: nn.Sequential, x: torch.Tensor) -> torch.Tensor:
    """``net(x)`` for an `mlp`, calling the same kernels without the module machinery.

    Bit-identical to ``net(x)``, and several times cheaper for the one-row batches of acting,
    where the per-module call overhead dominates. Use it without gradients.
    """
    for module in net:
        if isinstance(module, nn.Linear):
            x = functional.linear(x, module.weight, module.bias)
        elif isinstance(module, nn.ReLU):
            x = torch.relu_(x) if module.inplace else torch.relu(x)
        elif isinstance(module, nn.Tanh):
            x = torch.tanh(x)
        else:
            x = module(x)
    return x


class Actor(nn.Module):
    """Deterministic policy ``mu(s)``: a tanh MLP rescaled to the action bounds."""

    def __init__(self, obs_size: int, action_space: spaces.Box, hidden: Sequence[int]) -> None:
        super().__init__()
        act_size = int(np.prod(action_space.shape))
        self.net = mlp([obs_size, *hidden, act_size], nn.Tanh())
        low = torch.as_tensor(action_space.low.reshape(-1), dtype=torch.float32)
        high = torch.as_tensor(action_space.high.reshape(-1), dtype=torch.float32)
        self.register_buffer("action_scale", (high - low) / 2)
        self.register_buffer("action_bias", (high + low) / 2)

    def forward(self, obs: torch.Tensor) -> torch.Tensor:
        """The action for a batch of observations, within the action bounds."""
        return self.net(obs) * self.action_scale + self.action_bias

    def act(self, obs: torch.Tensor) -> torch.Tensor:
        """`forward` without gradients and module calls: the same numbers, for acting."""
        scale, bias = cast(torch.Tensor, self.action_scale), cast(torch.Tensor, self.action_bias)
        with torch.no_grad():
            return sequential_call(self.net, obs) * scale + bias

    def load_advisor(self, advisor: MLPAdvisor) -> None:
        """Copy the weights of an advisor of the same architecture (fine-tuning).

        Raises:
            ValueError: if the advisor's layers, activations or normalisation differ.
        """
        linears = [m for m in self.net if isinstance(m, nn.Linear)]
        shapes = [tuple(m.weight.shape[::-1]) for m in linears]
        if [w.shape for w in advisor.weights] != shapes:
            raise ValueError(
                f"cannot fine-tune from advisor {advisor.name!r}: its layers are "
                f"{[w.shape for w in advisor.weights]}, the actor's {shapes}"
            )
        if (advisor.activation, advisor.output_activation) != ("relu", "tanh"):
            raise ValueError(
                f"cannot fine-tune from advisor {advisor.name!r}: it uses "
                f"{advisor.activation}/{advisor.output_activation}, the actor relu/tanh"
            )
        if advisor.observation_transform is not None:
            raise ValueError(
                f"cannot fine-tune from advisor {advisor.name!r}: it normalises its observations"
            )
        with torch.no_grad():
            for linear, w, b in zip(linears, advisor.weights, advisor.biases, strict=True):
                linear.weight.copy_(torch.from_numpy(w.T.copy()))
                linear.bias.copy_(torch.from_numpy(b.copy()))

    def to_advisor(self, name: str) -> MLPAdvisor:
        """The actor as a numpy advisor (its tanh output declared in ``[-1, 1]``)."""
        linears = [m for m in self.net if isinstance(m, nn.Linear)]
        act_size = linears[-1].out_features
        return MLPAdvisor(
            [m.weight.detach().cpu().numpy().T for m in linears],
            [m.bias.detach().cpu().numpy() for m in linears],
            name=name,
            activation="relu",
            output_activation="tanh",
            action_space=spaces.Box(-1.0, 1.0, (act_size,)),
        )


class Critic(nn.Module):
    """``n`` action-value networks ``Q_i(s, a)`` evaluated together (TD3 uses two, IBRL an
    ensemble of five with LayerNorm)."""

    def __init__(
        self,
        obs_size: int,
        act_size: int,
        hidden: Sequence[int],
        n: int = 1,
        *,
        layer_norm: bool = False,
    ) -> None:
        super().__init__()
        self.q = nn.ModuleList(
            [mlp([obs_size + act_size, *hidden, 1], layer_norm=layer_norm) for _ in range(n)]
        )

    def forward(
        self, obs: torch.Tensor, action: torch.Tensor, members: Sequence[int] | None = None
    ) -> torch.Tensor:
        """``(n, B)`` values of the batch (of the listed ``members`` only, in their order)."""
        x = torch.cat([obs, action], dim=-1)
        nets = self.q if members is None else [self.q[i] for i in members]
        return torch.stack([q(x).squeeze(-1) for q in nets])

    def values(
        self, obs: torch.Tensor, action: torch.Tensor, members: Sequence[int] | None = None
    ) -> torch.Tensor:
        """`forward` without gradients and module calls: the same numbers, for acting."""
        with torch.no_grad():
            x = torch.cat([obs, action], dim=-1)
            nets = self.q if members is None else [self.q[i] for i in members]
            return torch.stack(
                [sequential_call(cast(nn.Sequential, q), x).squeeze(-1) for q in nets]
            )
