"""Advisors from TorchRL actors, rebuilt from their state dict as numpy MLPs.

TorchRL policies are ``TensorDictModule`` trees; what is saved is usually the state dict,
plus the code that rebuilds the module. This loader needs only the state dict and the
facts the code would hold: the kind of actor, the activation, and the action bounds.

* ``kind="mlp"``: a deterministic actor ``Actor(MLP(...))``; the action is the MLP's output
  (pass ``output_activation="tanh"`` when the MLP ends in one).
* ``kind="tanh_normal"``: ``ProbabilisticActor(... MLP -> NormalParamExtractor ...,
  distribution_class=TanhNormal, distribution_kwargs={"low": ..., "high": ...})``; its
  deterministic action is ``low + (high - low) * (tanh(loc) + 1) / 2``, ``loc`` being the first
  half of the MLP's output.
"""

from __future__ import annotations

import re
from collections.abc import Mapping
from pathlib import Path
from typing import Any, Literal

import numpy as np
from gymnasium import spaces
from numpy.typing import ArrayLike

from adapters._optional import require
from adapters.formats.bounds import BOUND_OPTION, bounds_box
from adapters.formats.registry import AdvisorFormat, Option, register_format
from advice_gym import MLPAdvisor
from advice_gym.errors import AdvisorFileError

__all__ = ["load_torchrl_advisor"]


def load_torchrl_advisor(
    source: str | Path | Mapping[str, Any] | Any,
    *,
    observation_space: spaces.Box,
    action_space: spaces.Box,
    kind: Literal["mlp", "tanh_normal"] = "tanh_normal",
    activation: str = "tanh",
    output_activation: str = "identity",
    low: ArrayLike | None = None,
    high: ArrayLike | None = None,
    name: str | None = None,
) -> MLPAdvisor:
    """Load a TorchRL MLP actor as an `MLPAdvisor`.

    Args:
        source: a file written by ``torch.save(actor.state_dict(), path)`` (read with
            ``weights_only=True``), a state dict, or the module itself.
        observation_space: the env's observation space.
        action_space: the env's action space.
        kind: ``"mlp"`` or ``"tanh_normal"`` (see the module docstring).
        activation: the MLP's hidden activation (TorchRL's ``MLP`` default is ``Tanh``).
        output_activation: ``kind="mlp"`` only: the activation after the last layer.
        low: ``kind="tanh_normal"``: the distribution's lower bounds, the source task's
            (default: the env's).
        high: its upper bounds, likewise.
        name: the advisor's name.
    """
    torch = require("torch", "torchrl", "Loading TorchRL advisors")
    label = Path(source) if isinstance(source, (str, Path)) else Path("<state dict>")
    state = _state_dict(source, torch)
    weights, biases = _mlp_layers(label, state)
    act_size = int(np.prod(action_space.shape))
    obs_size = int(np.prod(observation_space.shape))
    if weights[0].shape[0] != obs_size:
        raise AdvisorFileError(
            label, f"the actor takes {weights[0].shape[0]} inputs, the observations have {obs_size}"
        )
    if kind == "tanh_normal":
        if weights[-1].shape[1] != 2 * act_size:
            raise AdvisorFileError(
                label,
                f"a TanhNormal actor's MLP gives loc and scale: {2 * act_size} outputs "
                f"for {act_size} actions, this one gives {weights[-1].shape[1]}",
            )
        weights[-1], biases[-1] = weights[-1][:, :act_size], biases[-1][:act_size]
        return MLPAdvisor(
            weights,
            biases,
            name=name or label.stem,
            activation=activation,
            output_activation="tanh",
            action_space=spaces.Box(-1.0, 1.0, action_space.shape),
            source_action_space=bounds_box(action_space, low, high),
            metadata={"source": "torchrl", "kind": kind},
        )
    if kind != "mlp":
        raise ValueError(f"kind must be 'mlp' or 'tanh_normal', got {kind!r}")
    if weights[-1].shape[1] != act_size:
        raise AdvisorFileError(
            label, f"the actor gives {weights[-1].shape[1]} actions, the env takes {act_size}"
        )
    return MLPAdvisor(
        weights,
        biases,
        name=name or label.stem,
        activation=activation,
        output_activation=output_activation,
        metadata={"source": "torchrl", "kind": kind},
    )


def _state_dict(source: Any, torch: Any) -> dict[str, np.ndarray]:
    if isinstance(source, torch.nn.Module):
        raw: Any = source.state_dict()
    elif isinstance(source, Mapping):
        raw = source
    else:
        path = Path(source)
        try:
            raw = torch.load(path, map_location="cpu", weights_only=True)
        except FileNotFoundError:
            raise AdvisorFileError(path, "does not exist") from None
        except Exception as exc:
            raise AdvisorFileError(
                path, f"is not a weights-only torch state dict, or is damaged ({exc})"
            ) from exc
        if not isinstance(raw, Mapping):
            raise AdvisorFileError(path, f"holds a {type(raw).__name__}, not a state dict")
    return {str(k): v.detach().cpu().numpy() for k, v in raw.items() if hasattr(v, "detach")}


def _mlp_layers(label: Path, state: dict[str, np.ndarray]) -> tuple[list[Any], list[Any]]:
    """The linear layers in order: 2-D ``*.weight`` entries sorted by their numeric path."""
    layers = []
    for key, value in state.items():
        if key.endswith(".weight") and value.ndim == 2:
            prefix = key[: -len(".weight")]
            order = tuple(int(n) for n in re.findall(r"(?:^|\.)(\d+)(?=\.|$)", prefix))
            if prefix + ".bias" not in state:
                raise AdvisorFileError(label, f"layer {prefix!r} has no bias")
            layers.append((order, prefix, value, state[prefix + ".bias"]))
        elif key.endswith(".weight") and value.ndim != 1:
            raise AdvisorFileError(label, f"unsupported layer {key!r} of shape {value.shape}")
    if not layers:
        raise AdvisorFileError(label, "has no linear layers")
    layers.sort(key=lambda item: item[0])
    weights = [w.T for *_, w, _ in layers]
    biases = [b for *_, b in layers]
    for i in range(1, len(weights)):
        if weights[i].shape[0] != weights[i - 1].shape[1]:
            raise AdvisorFileError(
                label,
                f"layers {layers[i - 1][1]!r} and {layers[i][1]!r} do not chain "
                f"({weights[i - 1].shape[1]} outputs, {weights[i].shape[0]} inputs): "
                "not a plain MLP",
            )
    return weights, biases


register_format(
    AdvisorFormat(
        "torchrl",
        lambda path, **kwargs: load_torchrl_advisor(path, **kwargs),
        "TorchRL MLP actors saved as weights-only state dicts",
        {
            "kind": Option((str,), "the actor", "tanh_normal", ("tanh_normal", "mlp")),
            "activation": Option((str,), "the hidden activation", "tanh"),
            "output_activation": Option((str,), "kind=mlp: the last activation", "identity"),
            "low": BOUND_OPTION,
            "high": BOUND_OPTION,
        },
    )
)
