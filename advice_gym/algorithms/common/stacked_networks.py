"""Several MLPs of the same shape, stacked so that one batched matrix product runs them all.

`StackedMLP` holds ``G`` independent copies of an `mlp` (ReLU between layers, optionally a
tanh at the end) as parameters with a leading group dimension, and evaluates them with
``torch.baddbmm``: one kernel per layer for all the groups, where separate networks would
call one per layer and group. Gradients, optimiser steps and Polyak averaging of a stack act
on each group independently, so a stack of ``G`` networks trains as ``G`` separate ones do.
"""

from __future__ import annotations

from collections.abc import Sequence

import torch
from torch import nn

__all__ = ["StackedMLP", "linear_layers"]


def linear_layers(net: nn.Sequential) -> list[nn.Linear]:
    """The ``nn.Linear`` layers of an `mlp`, in order."""
    return [m for m in net if isinstance(m, nn.Linear)]


class StackedMLP(nn.Module):
    """``G`` MLPs of identical layer sizes evaluated together.

    Args:
        nets: the networks to stack (each an `mlp`: linear layers with ReLU between them,
            optionally ending in ``nn.Tanh``); their current weights are copied.

    Examples:
        >>> import torch
        >>> from advice_gym.algorithms.common.networks import mlp
        >>> torch.manual_seed(0) and None
        >>> nets = [mlp([3, 8, 2]) for _ in range(4)]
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
        self.output_tanh = tanh.pop()
        with torch.no_grad():
            self.weights = nn.ParameterList(
                nn.Parameter(torch.stack([net[i].weight.T for net in layers]).contiguous())
                for i in range(len(layers[0]))
            )  # (G, in, out): x @ W, as nn.Linear's x @ weight.T
            self.biases = nn.ParameterList(
                nn.Parameter(torch.stack([net[i].bias for net in layers])[:, None, :].clone())
                for i in range(len(layers[0]))
            )  # (G, 1, out)

    @property
    def groups(self) -> int:
        """``G``, how many networks the stack holds."""
        return int(self.weights[0].shape[0])

    def forward(self, x: torch.Tensor, groups: int | None = None) -> torch.Tensor:
        """Inputs ``(G, B, in)`` -> outputs ``(G, B, out)``; ``groups=g`` runs the first
        ``g`` networks only, on inputs ``(g, B, in)``."""
        last = len(self.weights) - 1
        for i, (weight, bias) in enumerate(zip(self.weights, self.biases, strict=True)):
            if groups is not None:
                weight, bias = weight[:groups], bias[:groups]
            x = torch.baddbmm(bias, x, weight)
            if i < last:
                x = torch.relu(x)
        return torch.tanh(x) if self.output_tanh else x

    @torch.no_grad()
    def copy_into(self, group: int, net: nn.Sequential) -> None:
        """Write network ``group``'s weights into ``net`` (an `mlp` of the same sizes)."""
        for layer, weight, bias in zip(linear_layers(net), self.weights, self.biases, strict=True):
            layer.weight.copy_(weight[group].T)
            layer.bias.copy_(bias[group, 0])
