"""Numpy MLP advisors, and their batched evaluation as one stacked product.

A 256x256 MLP evaluated with torch for a single observation costs more than a MuJoCo step
(module-call overhead dominates). The same network in numpy float32 costs a few
microseconds, and several networks of the same shape, stacked along a leading axis, cost
little more than one: `MLPStack` does that for `GuidedEnv`.
"""

from __future__ import annotations

from collections.abc import Callable, Mapping, Sequence
from typing import Any

import numpy as np
from gymnasium import spaces
from numpy.typing import ArrayLike, NDArray

from advice_gym.advisors.transforms import Normalize

__all__ = ["MLPAdvisor", "MLPStack", "ACTIVATIONS"]


Activation = Callable[[NDArray[np.float32], NDArray[np.float32]], NDArray[np.float32]]


def _relu(x: NDArray[np.float32], out: NDArray[np.float32]) -> NDArray[np.float32]:
    return np.maximum(x, 0.0, out=out)


def _tanh(x: NDArray[np.float32], out: NDArray[np.float32]) -> NDArray[np.float32]:
    return np.tanh(x, out=out)


def _elu(x: NDArray[np.float32], out: NDArray[np.float32]) -> NDArray[np.float32]:
    out[...] = np.where(x > 0, x, np.expm1(np.minimum(x, 0.0)))
    return out


def _sigmoid(x: NDArray[np.float32], out: NDArray[np.float32]) -> NDArray[np.float32]:
    out[...] = 1.0 / (1.0 + np.exp(-x))
    return out


def _identity(x: NDArray[np.float32], out: NDArray[np.float32]) -> NDArray[np.float32]:
    if out is not x:
        out[...] = x
    return out


ACTIVATIONS: dict[str, Activation] = {
    "relu": _relu,
    "tanh": _tanh,
    "elu": _elu,
    "sigmoid": _sigmoid,
    "identity": _identity,
}
"""Activation functions an `MLPAdvisor` may use, by name: ``f(x, out) -> out``."""


class MLPAdvisor:
    """A deterministic MLP policy evaluated in numpy float32.

    ``action = out_act(W_n · act(... act(W_1 · t(obs) + b_1) ...) + b_n)``, where ``t`` is the
    optional observation transform (e.g. `Normalize`).

    Args:
        weights: one matrix per layer, each of shape ``(in_features, out_features)``
            (note: the transpose of ``torch.nn.Linear.weight``).
        biases: one vector per layer, of shape ``(out_features,)``.
        name: the advisor's name.
        activation: hidden activation, a key of `ACTIVATIONS`.
        output_activation: activation of the last layer (``"tanh"`` for TD3/DDPG actors).
        observation_transform: applied to the observation batch first.
        action_space: the box the network's outputs live in when they are not physical
            actions (``Box(-1, 1)`` for a tanh actor); mapped onto ``source_action_space``.
        source_action_space: the action bounds of the task the network was trained on
            (default: taken to be the environment's).
        metadata: free-form facts about the network (where it was trained, its return...).

    Examples:
        >>> import numpy as np
        >>> advisor = MLPAdvisor([np.eye(2), -np.eye(2)], [np.zeros(2), np.zeros(2)],
        ...                      name="negate", output_activation="identity")
        >>> advisor(np.array([[1.0, 2.0]]))
        array([[-1., -2.]], dtype=float32)
    """

    def __init__(
        self,
        weights: Sequence[ArrayLike],
        biases: Sequence[ArrayLike],
        *,
        name: str,
        activation: str = "relu",
        output_activation: str = "tanh",
        observation_transform: Callable[[Any], Any] | None = None,
        action_space: spaces.Box | None = None,
        source_action_space: spaces.Box | None = None,
        metadata: Mapping[str, Any] | None = None,
    ) -> None:
        if not isinstance(name, str) or not name:
            raise ValueError(f"an advisor name must be a non-empty string, got {name!r}")
        if len(weights) == 0 or len(weights) != len(biases):
            raise ValueError(
                f"MLPAdvisor {name!r}: need as many bias vectors as weight matrices (at least "
                f"one); got {len(weights)} weights and {len(biases)} biases"
            )
        for key in (activation, output_activation):
            if key not in ACTIVATIONS:
                raise ValueError(
                    f"MLPAdvisor {name!r}: unknown activation {key!r}; choose from "
                    f"{sorted(ACTIVATIONS)}"
                )
        ws = [np.ascontiguousarray(w, dtype=np.float32) for w in weights]
        bs = [np.ascontiguousarray(b, dtype=np.float32) for b in biases]
        for i, (w, b) in enumerate(zip(ws, bs, strict=True)):
            if w.ndim != 2 or b.shape != (w.shape[1],):
                raise ValueError(
                    f"MLPAdvisor {name!r}: layer {i} has weight shape {w.shape} and bias shape "
                    f"{b.shape}; expected (in, out) and (out,)"
                )
            if i > 0 and w.shape[0] != ws[i - 1].shape[1]:
                raise ValueError(
                    f"MLPAdvisor {name!r}: layer {i} takes {w.shape[0]} inputs but layer {i - 1} "
                    f"gives {ws[i - 1].shape[1]}"
                )
            if not (np.all(np.isfinite(w)) and np.all(np.isfinite(b))):
                raise ValueError(f"MLPAdvisor {name!r}: layer {i} has non-finite parameters")
        self._name = name
        self.weights = ws
        self.biases = bs
        self.activation = activation
        self.output_activation = output_activation
        self.observation_transform = observation_transform
        self.action_space = action_space
        self.source_action_space = source_action_space
        self.metadata: dict[str, Any] = dict(metadata or {})

    @property
    def name(self) -> str:
        """The advisor's name."""
        return self._name

    @property
    def input_size(self) -> int:
        """Number of input features."""
        return int(self.weights[0].shape[0])

    @property
    def output_size(self) -> int:
        """Number of action dimensions."""
        return int(self.weights[-1].shape[1])

    @property
    def signature(self) -> tuple[Any, ...]:
        """What must match for two MLP advisors to be stacked: layer shapes and activations."""
        return (
            tuple(w.shape for w in self.weights),
            self.activation,
            self.output_activation,
        )

    def __call__(self, observations: Any) -> NDArray[np.float32]:
        """Return the network's actions for a batch of observations."""
        x = observations
        if self.observation_transform is not None:
            x = self.observation_transform(x)
        x = np.asarray(x, dtype=np.float32).reshape(np.shape(x)[0], -1)
        hidden = ACTIVATIONS[self.activation]
        last = len(self.weights) - 1
        for i, (w, b) in enumerate(zip(self.weights, self.biases, strict=True)):
            x = x @ w
            x += b
            x = ACTIVATIONS[self.output_activation](x, x) if i == last else hidden(x, x)
        return x

    def __repr__(self) -> str:
        sizes = [self.input_size] + [w.shape[1] for w in self.weights]
        return f"MLPAdvisor(name={self._name!r}, sizes={sizes}, activation={self.activation!r})"


class MLPStack:
    """Several `MLPAdvisor` of one signature evaluated as a single batched product.

    The weights are stacked to ``(K, in + 1, out)`` per layer, the bias folded in as a last
    input row, so that an observation batch ``(B, in)`` gives ``(K, B, out)`` in one
    ``matmul`` per layer and no separate bias additions. When no member transforms its
    observations, the first layers are laid side by side and applied in one product.
    Members whose transforms are all `Normalize`
    (or ``None``) are normalised together; any other transform is applied per member.

    Args:
        members: advisors with identical `MLPAdvisor.signature`.

    Examples:
        >>> import numpy as np
        >>> a = MLPAdvisor([np.eye(2)], [np.zeros(2)], name="a", output_activation="identity")
        >>> b = MLPAdvisor([2 * np.eye(2)], [np.ones(2)], name="b", output_activation="identity")
        >>> MLPStack([a, b])(np.array([[1.0, 2.0]]))[:, 0]
        array([[1., 2.],
               [3., 5.]], dtype=float32)
    """

    def __init__(self, members: Sequence[MLPAdvisor]) -> None:
        if not members:
            raise ValueError("MLPStack needs at least one member")
        signature = members[0].signature
        for member in members[1:]:
            if member.signature != signature:
                raise ValueError(
                    f"MLPStack: {member.name!r} has signature {member.signature}, "
                    f"{members[0].name!r} has {signature}"
                )
        self.members = tuple(members)
        # (K, in + 1, out): the last input row holds the bias.
        self.weights = [
            np.ascontiguousarray(
                np.stack([np.vstack([m.weights[i], m.biases[i][None]]) for m in members])
            )
            for i in range(len(members[0].weights))
        ]
        self._sizes = [members[0].input_size] + [w.shape[1] for w in members[0].weights]
        self._hidden = ACTIVATIONS[members[0].activation]
        self._output = ACTIVATIONS[members[0].output_activation]

        transforms = [m.observation_transform for m in members]
        self._per_member = not all(t is None or isinstance(t, Normalize) for t in transforms)
        self._shared_input = all(t is None for t in transforms)
        self._normalization: tuple[NDArray[np.float32], ...] | None = None
        if not self._per_member and not self._shared_input:
            k, size = len(members), self._sizes[0]
            mean = np.zeros((k, 1, size), dtype=np.float32)
            scale = np.ones_like(mean)
            clip = np.full((k, 1, 1), np.inf, dtype=np.float32)
            for i, t in enumerate(transforms):
                if isinstance(t, Normalize):
                    mean[i, 0] = t.mean.reshape(-1)
                    scale[i, 0] = t.scale.reshape(-1)
                    clip[i] = np.inf if t.clip is None else t.clip
            self._normalization = (mean, scale, clip)
        # Shared input: first layers side by side, (in + 1, K * hidden).
        self._first_side_by_side = np.ascontiguousarray(np.concatenate(list(self.weights[0]), 1))
        self._buffers: tuple[int, list[NDArray[np.float32]]] | None = None

    def __len__(self) -> int:
        return len(self.members)

    def _inputs_with_ones(self, batch: int) -> list[NDArray[np.float32]]:
        """Reusable layer inputs for a batch size, each with a trailing column of ones."""
        if self._buffers is None or self._buffers[0] != batch:
            k = len(self.members)
            shared = np.ones((batch, self._sizes[0] + 1), dtype=np.float32)
            stacked = [np.ones((k, batch, n + 1), dtype=np.float32) for n in self._sizes[:-1]]
            self._buffers = (batch, [shared, *stacked])
        return self._buffers[1]

    def __call__(self, observations: Any) -> NDArray[np.float32]:
        """Return the actions of every member, shape ``(K, B, action_size)``."""
        k = len(self.members)
        if self._per_member:
            parts = [
                np.asarray(
                    observations
                    if m.observation_transform is None
                    else m.observation_transform(observations),
                    dtype=np.float32,
                )
                for m in self.members
            ]
            x = np.stack([p.reshape(p.shape[0], -1) for p in parts])
        else:
            x = np.asarray(observations, dtype=np.float32)
            x = x.reshape(x.shape[0], -1)
        batch = x.shape[-2]
        if x.shape[-1] != self._sizes[0]:
            raise ValueError(
                f"MLPStack: observations have {x.shape[-1]} features, the networks take "
                f"{self._sizes[0]}"
            )
        buffers = self._inputs_with_ones(batch)
        if self._shared_input:
            buffers[0][:, :-1] = x
            x = (buffers[0] @ self._first_side_by_side).reshape(batch, k, -1).transpose(1, 0, 2)
        else:
            layer_input = buffers[1]
            if self._normalization is not None:
                mean, scale, clip = self._normalization
                x = (x - mean) * scale
                np.clip(x, -clip, clip, out=x)
            layer_input[..., :-1] = x
            x = np.matmul(layer_input, self.weights[0])
        for i in range(1, len(self.weights)):
            layer_input = buffers[i + 1]
            self._hidden(x, layer_input[..., :-1])
            x = np.matmul(layer_input, self.weights[i])
        return self._output(x, x)
