"""The advisor library: every advisor of a GuidedEnv evaluated on a batch of observations.

`AdvisorLibrary` owns what `GuidedEnv` (and a vector env's batched
path) need to turn observations into advice: it checks the advisors, groups MLPs of one shape
into stacked products, maps each advisor's actions into the environment's units, clips them to
the bounds, and decides what happens when an advisor fails. One call:
``advice, valid = library(observations)``.

**What an advisor's action means.** Advice is the action an advisor would take on its *source*
task, in that task's units: a network whose raw output lives in a declared ``action_space``
(``Box(-1, 1)`` for a tanh output) is mapped linearly onto its ``source_action_space`` (the
bounds of the task it was trained on, which SB3 zips and native files record). The result is
clipped to the target's bounds; it is never stretched onto them. Where an advisor does not say
what its source's bounds were, they are taken to be the target's.
"""

from __future__ import annotations

import math
import warnings
from collections.abc import Sequence
from typing import Any, Literal

import numpy as np
from gymnasium import spaces
from numpy.typing import NDArray

from advice_gym.advisors.base import (
    Advisor,
    advisor_action_space,
    advisor_source_space,
    observation_batch_size,
)
from advice_gym.advisors.mlp import MLPAdvisor, MLPStack
from advice_gym.advisors.random import RandomAdvisor
from advice_gym.advisors.transforms import action_rescaling
from advice_gym.errors import AdvisorError

__all__ = ["AdvisorLibrary", "RESERVED_NAMES"]

RESERVED_NAMES = frozenset({"agent", "student"})
"""Names no advisor may take: they label the agent's own actions in counts and metrics."""

_Failure = tuple[int, str, Any, BaseException | None, "NDArray[np.bool_] | None"]
"""``(advisor index, what went wrong, the bad value, the exception, the failed rows or None
for all of them)``."""


class AdvisorLibrary:
    """Evaluate a library of advisors on a batch of observations, in the env's action units.

    Args:
        advisors: the advisors, in the order of the advice rows; names must be unique.
        action_space: the environment's ``Box`` action space.
        on_error: ``"raise"`` raises an `AdvisorError` for an advisor
            that raises or returns a wrong shape, NaN or inf; ``"mask"`` marks its advice
            invalid instead (the row holds the middle of the action space), warns once per
            advisor, and counts the failure in `failure_counts`.

    Examples:
        >>> import numpy as np
        >>> from gymnasium import spaces
        >>> from advice_gym import CallableAdvisor
        >>> half = CallableAdvisor(lambda obs: np.full((len(obs), 2), 0.5), name="half")
        >>> library = AdvisorLibrary([half], spaces.Box(-1.0, 1.0, (2,)))
        >>> advice, valid = library(np.zeros((3, 4)))  # 3 observations
        >>> advice.shape, valid.shape, float(advice[2, 0, 1])
        ((3, 1, 2), (3, 1), 0.5)
    """

    def __init__(
        self,
        advisors: Sequence[Advisor],
        action_space: spaces.Box,
        *,
        on_error: Literal["raise", "mask"] = "raise",
    ) -> None:
        if not isinstance(action_space, spaces.Box):
            raise ValueError(
                "an advisor library needs a continuous (gymnasium.spaces.Box) action space, got "
                f"{type(action_space).__name__}"
            )
        if on_error not in ("raise", "mask"):
            raise ValueError(f"on_error must be 'raise' or 'mask', got {on_error!r}")
        library = list(advisors)
        if not library:
            raise ValueError("an advisor library needs at least one advisor")
        _check_names(library)
        self.advisors: tuple[Advisor, ...] = tuple(library)
        self.names: tuple[str, ...] = tuple(a.name for a in library)
        self.action_space = action_space
        self.on_error = on_error
        self.failure_counts: NDArray[np.int64] = np.zeros(len(library), dtype=np.int64)
        """Evaluations in which each advisor failed and was masked (``on_error="mask"``)."""

        self._action_shape = action_space.shape
        self._low = action_space.low.astype(np.float32)
        self._high = action_space.high.astype(np.float32)
        bounded = np.isfinite(self._low) & np.isfinite(self._high)
        self.neutral: NDArray[np.float32] = np.where(
            bounded, (self._low + self._high) / 2, 0.0
        ).astype(np.float32)
        """The action a masked advisor's row holds: the middle of the bounds."""
        maps = [_output_map(a, action_space) for a in library]
        self._scale: NDArray[np.float32] | None = None
        self._offset: NDArray[np.float32] | None = None
        if any(m is not None for m in maps):
            ones = np.ones(action_space.shape, np.float32)
            zeros = np.zeros(action_space.shape, np.float32)
            self._scale = np.stack([ones if m is None else m[0] for m in maps])[:, None]
            self._offset = np.stack([zeros if m is None else m[1] for m in maps])[:, None]
        self._needs_clip = not all(
            _within_bounds(a, m, action_space) for a, m in zip(library, maps, strict=True)
        )
        self._groups = _plan_evaluation(library)
        self._warned = np.zeros(len(library), dtype=bool)

    def __len__(self) -> int:
        return len(self.advisors)

    def seed(self, seed: int) -> None:
        """Seed every advisor that has a ``seed`` method, each from its own derived stream."""
        children = np.random.SeedSequence(seed).spawn(len(self.advisors))
        for advisor, child in zip(self.advisors, children, strict=True):
            seeder = getattr(advisor, "seed", None)
            if callable(seeder):
                seeder(int(child.generate_state(1, dtype=np.uint32)[0]))

    def __call__(self, observations: Any) -> tuple[NDArray[np.float32], NDArray[np.bool_]]:
        """Advice for a batch of ``N`` observations (an array, or a dict of arrays).

        Returns:
            ``(advice, valid)``: advice ``(N, K, *action_shape)`` float32 in the env's bounds,
            and ``valid`` ``(N, K)``, false where an advisor failed and was masked. Both are
            new arrays at every call.

        Raises:
            AdvisorError: with ``on_error="raise"``, for the first advisor that fails.
        """
        batch = observation_batch_size(observations)
        advice = np.empty((len(self.advisors), batch, *self._action_shape), dtype=np.float32)
        failures: list[_Failure] = []
        for rows, indices, evaluator in self._groups:
            if isinstance(evaluator, MLPStack):
                try:
                    advice[rows] = evaluator(observations).reshape(
                        len(indices), batch, *self._action_shape
                    )
                except Exception:  # find which member fails, one at a time
                    for k in indices:
                        self._evaluate_one(k, observations, batch, advice, failures)
            else:
                self._evaluate_one(rows, observations, batch, advice, failures)
        if not math.isfinite(advice.sum()):  # one cheap test; the exact one only on failure
            failed = {f[0] for f in failures}
            finite = np.isfinite(advice.reshape(len(advice), batch, -1))
            bad = np.asarray(~finite.all(axis=2), dtype=bool)
            for found in np.flatnonzero(bad.any(axis=1)).tolist():
                if found not in failed:
                    rows = bad[found]
                    value = advice[found][rows][:1]
                    failures.append((found, "returned non-finite values", value, None, rows))
        valid = np.ones((len(self.advisors), batch), dtype=bool)
        if failures:  # the healthy path pays for none of this
            for index, problem, value, cause, rows in sorted(failures, key=lambda f: f[0]):
                self._fail(index, observations, problem, value, cause)
                valid[index] = False if rows is None else ~rows
            advice[~valid] = self.neutral
        if self._scale is not None and self._offset is not None:
            advice *= self._scale
            advice += self._offset
        if self._needs_clip:
            np.maximum(advice, self._low, out=advice)
            np.minimum(advice, self._high, out=advice)
        if batch == 1:  # (K, 1, A) -> (1, K, A) is a free reshape
            return advice.reshape(1, *advice.shape[:1], *advice.shape[2:]), valid.reshape(1, -1)
        return np.ascontiguousarray(np.swapaxes(advice, 0, 1)), np.ascontiguousarray(valid.T)

    # ------------------------------------------------------------------ failures
    def _evaluate_one(
        self,
        k: int,
        observations: Any,
        batch: int,
        advice: NDArray[np.float32],
        failures: list[_Failure],
    ) -> None:
        """Evaluate advisor ``k`` into ``advice[k]``, or record why it failed."""
        try:
            out = np.asarray(self.advisors[k](observations))
        except Exception as exc:
            failures.append((k, f"raised {type(exc).__name__}: {exc}", None, exc, None))
            return
        expected = (batch, *self._action_shape)
        if out.shape != expected:
            failures.append(
                (
                    k,
                    f"returned an array of shape {out.shape}, expected {expected}",
                    None,
                    None,
                    None,
                )
            )
            return
        try:
            advice[k] = out
        except (TypeError, ValueError) as exc:
            failures.append((k, f"returned values of dtype {out.dtype}", None, exc, None))

    def _fail(
        self, k: int, observations: Any, problem: str, value: Any, cause: BaseException | None
    ) -> None:
        """Raise an `AdvisorError` for advisor ``k``, or count and warn (mask policy)."""
        name = self.names[k]
        shape = (
            {key: np.shape(v) for key, v in observations.items()}
            if isinstance(observations, dict)
            else np.shape(observations)
        )
        shown = "" if value is None else f" ({np.array2string(np.asarray(value), threshold=8)})"
        message = (
            f"advisor {name!r} (index {k}) {problem}{shown} for an observation batch of "
            f"shape {shape}"
        )
        if self.on_error == "raise":
            raise AdvisorError(message, advisor=name, index=k) from cause
        self.failure_counts[k] += 1
        if not self._warned[k]:
            self._warned[k] = True
            warnings.warn(f"{message}; masking it (on_advisor_error='mask')", stacklevel=4)


def _check_names(library: list[Any]) -> None:
    seen: dict[str, int] = {}
    for index, advisor in enumerate(library):
        name = getattr(advisor, "name", None)
        if not isinstance(advisor, Advisor) or not isinstance(name, str):
            raise TypeError(
                f"advisor at index {index} ({type(advisor).__name__}) does not satisfy the "
                "Advisor protocol: it needs a str `name` and `__call__(observations)`; wrap "
                "plain functions and torch modules with advice_gym.as_advisor"
            )
        if not name:
            raise ValueError(f"advisor at index {index} has an empty name")
        if name in RESERVED_NAMES:
            raise ValueError(f"advisor at index {index}: the name {name!r} is reserved")
        if name in seen:
            hint = (
                " (GuidedEnv adds a random advisor named 'random'; pass random_advisor=False "
                "or rename yours)"
                if name == "random"
                else ""
            )
            raise ValueError(
                f"duplicate advisor name {name!r} at indices {seen[name]} and {index}{hint}"
            )
        seen[name] = index


def _output_map(
    advisor: Advisor, action_space: spaces.Box
) -> tuple[NDArray[np.float32], NDArray[np.float32]] | None:
    """``(scale, offset)`` from an advisor's raw outputs to physical actions, or None (identity).

    Raw outputs in a declared ``action_space`` go onto the source's bounds when the advisor
    names them, else onto the target's. An advisor that declares no output box returns
    physical actions already.
    """
    raw = advisor_action_space(advisor)
    source = advisor_source_space(advisor)
    who = f"advisor {advisor.name!r}"
    if source is not None and source.shape != action_space.shape:
        raise ValueError(
            f"{who}: its source task's actions have shape {source.shape} but the environment's "
            f"have shape {action_space.shape}"
        )
    if raw is None:
        return None
    return action_rescaling(raw, source if source is not None else action_space, who=who)


def _within_bounds(
    advisor: Advisor,
    mapping: tuple[NDArray[np.float32], NDArray[np.float32]] | None,
    action_space: spaces.Box,
) -> bool:
    """Whether ``advisor``'s mapped outputs provably lie in ``action_space`` without clipping."""
    if isinstance(advisor, RandomAdvisor):
        low, high = advisor.action_space.low, advisor.action_space.high
    elif isinstance(advisor, MLPAdvisor) and advisor.output_activation in ("tanh", "sigmoid"):
        low = np.full(action_space.shape, -1.0 if advisor.output_activation == "tanh" else 0.0)
        high = np.ones(action_space.shape)
    else:
        return False
    if mapping is not None:
        scale, offset = mapping
        low, high = low * scale + offset, high * scale + offset
        low, high = np.minimum(low, high), np.maximum(low, high)
    return bool(np.all(action_space.low <= low) and np.all(action_space.high >= high))


def _plan_evaluation(library: Sequence[Advisor]) -> list[tuple[Any, list[int], Any]]:
    """Group MLP advisors of one signature into stacks; every other advisor stands alone.

    Each group is ``(rows, indices, evaluator)``: ``rows`` indexes the advice array (a slice
    when the indices are contiguous, which is cheaper), ``indices`` lists the advisors.
    """
    stacks: dict[tuple[Any, ...], list[int]] = {}
    groups: list[tuple[Any, list[int], Any]] = []
    for k, advisor in enumerate(library):
        if isinstance(advisor, MLPAdvisor):
            stacks.setdefault(advisor.signature, []).append(k)
        else:
            groups.append((k, [k], advisor))
    for indices in stacks.values():
        contiguous = indices == list(range(indices[0], indices[-1] + 1))
        rows = slice(indices[0], indices[-1] + 1) if contiguous else indices
        members = [library[k] for k in indices]
        groups.append((rows, indices, MLPStack(members)))  # type: ignore[arg-type]
    return groups
