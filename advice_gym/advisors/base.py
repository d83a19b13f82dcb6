"""The `Advisor` protocol and the small helpers that turn other objects into advisors."""

from __future__ import annotations

from collections.abc import Callable
from typing import Any, Protocol, runtime_checkable

import numpy as np
from gymnasium import spaces
from numpy.typing import NDArray

__all__ = [
    "Advisor",
    "SeedableAdvisor",
    "CallableAdvisor",
    "TorchModuleAdvisor",
    "as_advisor",
    "advisor_action_space",
    "advisor_source_space",
    "observation_batch_size",
]


@runtime_checkable
class Advisor(Protocol):
    """A policy that proposes actions for a batch of observations.

    An advisor maps a batch of observations of shape ``(B, *obs_shape)`` (or, for a ``Dict``
    observation space, a dict of such batches) to a batch of actions of shape
    ``(B, *action_shape)``. It has a ``name``, unique within a library.

    Two optional attributes are read when present:

    * ``action_space`` (`gymnasium.spaces.Box`): the box the advisor's returned values
      live in, when they are not actions in physical units (``Box(-1, 1)`` for a tanh
      output). They are mapped linearly onto ``source_action_space``, or onto the
      environment's bounds when the advisor names no source.
    * ``source_action_space`` (`gymnasium.spaces.Box`): the action bounds of the task
      the advisor was trained on. Advice means what it meant there; it is clipped to the
      environment's bounds, never stretched onto them.
    * ``seed(seed: int | None) -> None``: called by `GuidedEnv.reset` with a seed derived
      from ``reset(seed=...)``, so that stochastic advisors are reproducible.

    Examples:
        >>> import numpy as np
        >>> class Zero:
        ...     name = "zero"
        ...     def __call__(self, observations):
        ...         return np.zeros((len(observations), 3), dtype=np.float32)
        >>> isinstance(Zero(), Advisor)
        True
    """

    @property
    def name(self) -> str:
        """A name for this advisor, unique within a library."""
        ...

    def __call__(self, observations: Any) -> NDArray[np.floating[Any]]:
        """Return the advised actions, shape ``(B, *action_shape)``, for a batch of observations."""
        ...


@runtime_checkable
class SeedableAdvisor(Advisor, Protocol):
    """An `Advisor` whose draws can be seeded (e.g. `RandomAdvisor`)."""

    def seed(self, seed: int | None) -> None:
        """Re-seed the advisor's random number generator."""
        ...


def _declared_box(advisor: Advisor, attribute: str) -> spaces.Box | None:
    space = getattr(advisor, attribute, None)
    if space is not None and not isinstance(space, spaces.Box):
        raise TypeError(
            f"advisor {advisor.name!r} declares an {attribute} of type {type(space).__name__}; "
            "only gymnasium.spaces.Box is supported"
        )
    return space


def advisor_action_space(advisor: Advisor) -> spaces.Box | None:
    """Return the advisor's declared ``action_space``, or ``None`` when it declares none.

    Raises:
        TypeError: if the advisor declares an ``action_space`` that is not a ``Box``.
    """
    return _declared_box(advisor, "action_space")


def advisor_source_space(advisor: Advisor) -> spaces.Box | None:
    """Return the advisor's ``source_action_space`` (its source task's bounds), or ``None``.

    Raises:
        TypeError: if the advisor declares one that is not a ``Box``.
    """
    return _declared_box(advisor, "source_action_space")


def observation_batch_size(observations: Any) -> int:
    """The leading dimension of an observation batch (an array, or a dict of arrays).

    Examples:
        >>> import numpy as np
        >>> observation_batch_size({"pos": np.zeros((4, 2)), "vel": np.zeros((4, 1))})
        4
    """
    if isinstance(observations, dict):
        first = next(iter(observations.values()))
        return int(np.shape(first)[0])
    return int(np.shape(observations)[0])


class CallableAdvisor:
    """An advisor made from a plain function of a batch of observations.

    Args:
        fn: maps a batch of observations ``(B, *obs_shape)`` to actions ``(B, *action_shape)``.
        name: the advisor's name.
        action_space: the box ``fn``'s values live in, when they are not physical actions
            (e.g. ``Box(-1, 1)``); they are mapped onto ``source_action_space`` (or the env's).
        source_action_space: the action bounds of the task ``fn`` was made for.
        observation_transform: applied to the observation batch before ``fn`` (e.g.
            `Normalize`).

    Examples:
        >>> import numpy as np
        >>> advisor = CallableAdvisor(lambda obs: -obs[:, :2], name="push-back")
        >>> advisor(np.ones((1, 4)))
        array([[-1., -1.]])
    """

    def __init__(
        self,
        fn: Callable[[Any], Any],
        name: str,
        *,
        action_space: spaces.Box | None = None,
        source_action_space: spaces.Box | None = None,
        observation_transform: Callable[[Any], Any] | None = None,
    ) -> None:
        if not callable(fn):
            raise TypeError(
                f"CallableAdvisor {name!r}: fn must be callable, got {type(fn).__name__}"
            )
        if not isinstance(name, str) or not name:
            raise ValueError(f"an advisor name must be a non-empty string, got {name!r}")
        if action_space is not None and not isinstance(action_space, spaces.Box):
            raise TypeError(
                f"CallableAdvisor {name!r}: action_space must be a gymnasium.spaces.Box, "
                f"got {type(action_space).__name__}"
            )
        self._fn = fn
        self._name = name
        self.action_space = action_space
        self.source_action_space = source_action_space
        self.observation_transform = observation_transform

    @property
    def name(self) -> str:
        """The advisor's name."""
        return self._name

    def __call__(self, observations: Any) -> NDArray[np.floating[Any]]:
        """Return ``fn`` of the (transformed) observation batch as an array."""
        if self.observation_transform is not None:
            observations = self.observation_transform(observations)
        return np.asarray(self._fn(observations))

    def __repr__(self) -> str:
        return f"CallableAdvisor(name={self._name!r})"


class TorchModuleAdvisor:
    """An advisor made from a ``torch.nn.Module`` mapping observations to actions.

    The module runs in ``eval`` mode under ``torch.no_grad()`` on ``device``. This is the
    flexible path; for plain MLPs the numpy `MLPAdvisor`
    is several times faster per step (see ``benchmarks/guided_env_overhead.py``).

    Args:
        module: the policy network.
        name: the advisor's name.
        action_space: the box the module's outputs live in when they are not physical actions
            (e.g. ``[-1, 1]`` for a tanh output).
        source_action_space: the action bounds of the task the module was trained on.
        observation_transform: applied to the numpy observation batch first.
        device: where the module runs.
    """

    def __init__(
        self,
        module: Any,
        name: str,
        *,
        action_space: spaces.Box | None = None,
        source_action_space: spaces.Box | None = None,
        observation_transform: Callable[[Any], Any] | None = None,
        device: str = "cpu",
    ) -> None:
        try:
            import torch
        except ImportError as exc:  # pragma: no cover - depends on the installation
            raise ImportError(
                "TorchModuleAdvisor needs PyTorch: pip install 'advice-gym[torch]'"
            ) from exc
        if not isinstance(module, torch.nn.Module):
            raise TypeError(
                f"TorchModuleAdvisor {name!r}: expected a torch.nn.Module, "
                f"got {type(module).__name__}"
            )
        self._module = module.to(device).eval()
        self._device = torch.device(device)
        self._name = name
        self.action_space = action_space
        self.source_action_space = source_action_space
        self.observation_transform = observation_transform
        try:
            self._dtype = next(module.parameters()).dtype
        except StopIteration:
            self._dtype = torch.float32

    @property
    def name(self) -> str:
        """The advisor's name."""
        return self._name

    def __call__(self, observations: Any) -> NDArray[np.floating[Any]]:
        """Run the module on the observation batch and return a numpy array."""
        if self.observation_transform is not None:
            observations = self.observation_transform(observations)
        import torch

        with torch.no_grad():
            x = torch.as_tensor(np.asarray(observations), dtype=self._dtype, device=self._device)
            out = self._module(x)
        return np.asarray(out.detach().cpu().numpy())

    def __repr__(self) -> str:
        return f"TorchModuleAdvisor(name={self._name!r}, module={type(self._module).__name__})"


def as_advisor(obj: Any, name: str | None = None, **kwargs: Any) -> Advisor:
    """Turn ``obj`` into an `Advisor`.

    Accepts an object that already satisfies the protocol (returned unchanged unless a
    ``name`` or keyword arguments are given), a ``torch.nn.Module`` (wrapped in
    `TorchModuleAdvisor`) or a plain callable (wrapped in `CallableAdvisor`).

    Args:
        obj: the policy.
        name: the name to give it; required for callables and modules without one.
        **kwargs: forwarded to the wrapper (``action_space``, ``observation_transform``, ...).

    Examples:
        >>> import numpy as np
        >>> advisor = as_advisor(lambda obs: np.zeros((len(obs), 1)), name="idle")
        >>> advisor.name
        'idle'
    """
    if (
        isinstance(obj, Advisor)
        and name is None
        and not kwargs
        and isinstance(getattr(obj, "name", None), str)
    ):
        return obj
    torch_module = _torch_module_type()
    if torch_module is not None and isinstance(obj, torch_module):
        if name is None:
            raise ValueError("as_advisor: a torch module needs a name=")
        return TorchModuleAdvisor(obj, name, **kwargs)
    if callable(obj):
        resolved = name if name is not None else getattr(obj, "__name__", None)
        if not resolved or resolved == "<lambda>":
            raise ValueError("as_advisor: give the callable a name= (lambdas have none)")
        return CallableAdvisor(obj, resolved, **kwargs)
    raise TypeError(f"as_advisor: cannot make an advisor from {type(obj).__name__}")


def _torch_module_type() -> type | None:
    """Return ``torch.nn.Module`` when torch is already imported, without importing it."""
    import sys

    torch = sys.modules.get("torch")
    return None if torch is None else torch.nn.Module
