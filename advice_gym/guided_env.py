"""The :class:`GuidedEnv` wrapper: a library of advisors, their advice in ``info``, commitment."""

from __future__ import annotations

import math
import warnings
from collections.abc import Sequence
from typing import Any, Literal, SupportsFloat

import gymnasium as gym
import numpy as np
from gymnasium import spaces
from gymnasium.core import ActType, ObsType
from numpy.typing import NDArray

from advice_gym.advisors.base import Advisor, advisor_action_space
from advice_gym.advisors.mlp import MLPAdvisor, MLPStack
from advice_gym.advisors.random import RandomAdvisor
from advice_gym.advisors.transforms import action_rescaling
from advice_gym.errors import AdvisorError

__all__ = ["GuidedEnv", "AGENT", "request_commitments"]

AGENT = -1
"""The value of ``info["acted_by"]`` when the agent's own action was executed."""

_RESERVED_NAMES = frozenset({"agent"})


class GuidedEnv(gym.Wrapper[ObsType, ActType, ObsType, ActType], gym.utils.RecordConstructorArgs):
    """Expose what a library of advisor policies would do, and follow one on request.

    The observation and action spaces are those of ``env``. After :meth:`reset` and after
    every :meth:`step`, the info dict holds the advice for the observation just returned:

    * ``info["advice"]``: float32 array ``(K, *action_shape)``, one row per advisor in the
      order of :attr:`advisor_names`, clipped to the action space;
    * ``info["advice_valid"]``: bool array ``(K,)``, false for an advisor masked at this step
      (only with ``on_advisor_error="mask"``);
    * ``info["commitment_left"]``: steps the current commitment still overrides the agent.

    After :meth:`step` also:

    * ``info["executed_action"]``: float32 array, the action the environment received;
    * ``info["acted_by"]``: the advisor index whose action was executed, or :data:`AGENT` (-1).

    **Commitment** (LEA, sec. 3.8): :meth:`commit` makes the wrapper execute advisor ``k``'s
    advice, in place of the agent's action, for the next ``commitment`` steps (the current
    one included). It ends early with the episode. An agent that never commits is never
    overridden. :attr:`act_counts` counts who acted.

    Args:
        env: the environment, with a ``Box`` action space.
        advisors: the advisor library, in the order of the ``advice`` rows.
        commitment: length ``C`` of a commitment, in steps (paper: 5).
        random_advisor: append a :class:`~advice_gym.advisors.random.RandomAdvisor` named
            ``"random"`` (the paper adds one, sec. 3.6); its draws follow ``reset(seed=...)``.
        on_advisor_error: ``"raise"`` stops on an advisor that raises or returns a wrong shape,
            NaN or inf, with an :class:`~advice_gym.errors.AdvisorError`; ``"mask"`` marks it
            invalid for that step instead (its row is the middle of the action space), warns
            once, and counts it in :attr:`failure_counts`.

    Example:
        >>> import gymnasium as gym
        >>> import numpy as np
        >>> from advice_gym import CallableAdvisor, GuidedEnv
        >>> idle = CallableAdvisor(lambda obs: np.zeros((len(obs), 3)), name="idle")
        >>> env = GuidedEnv(gym.make("Hopper-v5"), [idle], commitment=5)
        >>> obs, info = env.reset(seed=0)
        >>> env.advisor_names, info["advice"].shape
        (('idle', 'random'), (2, 3))
        >>> env.commit("idle")
        >>> obs, reward, terminated, truncated, info = env.step(env.action_space.sample())
        >>> int(info["acted_by"]), int(info["commitment_left"])
        (0, 4)
    """

    def __init__(
        self,
        env: gym.Env[ObsType, ActType],
        advisors: Sequence[Advisor],
        *,
        commitment: int = 5,
        random_advisor: bool = True,
        on_advisor_error: Literal["raise", "mask"] = "raise",
    ) -> None:
        gym.utils.RecordConstructorArgs.__init__(
            self,
            _disable_deepcopy=True,  # advisors may hold large or unpicklable models
            advisors=advisors,
            commitment=commitment,
            random_advisor=random_advisor,
            on_advisor_error=on_advisor_error,
        )
        gym.Wrapper.__init__(self, env)

        action_space = env.action_space
        if not isinstance(action_space, spaces.Box):
            raise ValueError(
                "GuidedEnv needs a continuous (gymnasium.spaces.Box) action space, got "
                f"{type(action_space).__name__}"
            )
        if isinstance(commitment, bool) or not isinstance(commitment, (int, np.integer)):
            raise ValueError(f"commitment must be an integer >= 1, got {commitment!r}")
        if commitment < 1:
            raise ValueError(f"commitment must be >= 1 (a number of steps), got {commitment}")
        if on_advisor_error not in ("raise", "mask"):
            raise ValueError(
                f"on_advisor_error must be 'raise' or 'mask', got {on_advisor_error!r}"
            )
        library = list(advisors)
        if not library:
            raise ValueError(
                "GuidedEnv needs at least one advisor; for a library of random advisors only, "
                "pass [RandomAdvisor(env.action_space, name=...)] explicitly"
            )
        if random_advisor:
            library.append(RandomAdvisor(action_space, name="random"))
        self._validate_library(library)

        self.advisors: tuple[Advisor, ...] = tuple(library)
        self.advisor_names: tuple[str, ...] = tuple(a.name for a in library)
        self.commitment = int(commitment)
        self.on_advisor_error = on_advisor_error

        self._action_shape = action_space.shape
        self._low = action_space.low.astype(np.float32)
        self._high = action_space.high.astype(np.float32)
        bounded = np.isfinite(self._low) & np.isfinite(self._high)
        self._neutral = np.where(bounded, (self._low + self._high) / 2, 0.0).astype(np.float32)
        self._scale, self._offset = self._rescaling(library, action_space)
        self._groups = _plan_evaluation(library)

        n = len(library)
        self.act_counts: NDArray[np.int64] = np.zeros(n + 1, dtype=np.int64)
        """Steps each advisor acted (first K entries) and the agent acted (last entry)."""
        self.failure_counts: NDArray[np.int64] = np.zeros(n, dtype=np.int64)
        """Steps each advisor failed and was masked (``on_advisor_error="mask"``)."""
        self._warned = np.zeros(n, dtype=bool)
        self._committed: int | None = None
        self._steps_left = 0
        self._advice = np.zeros((n, *self._action_shape), dtype=np.float32)
        self._batch_of_one = (1, *self._action_shape)
        self._all_valid = np.ones(n, dtype=bool)
        self._valid = self._all_valid.copy()
        self._needs_clip = not all(_within_bounds(a, action_space) for a in library)

    # ------------------------------------------------------------------ construction helpers
    @staticmethod
    def _validate_library(library: list[Any]) -> None:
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
            if name in _RESERVED_NAMES:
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

    @staticmethod
    def _rescaling(
        library: list[Advisor], action_space: spaces.Box
    ) -> tuple[NDArray[np.float32] | None, NDArray[np.float32] | None]:
        """Per-row scale and offset mapping each advisor's bounds to the env's (None if none)."""
        n = len(library)
        scale = np.ones((n, *action_space.shape), dtype=np.float32)
        offset = np.zeros_like(scale)
        any_rescaled = False
        for k, advisor in enumerate(library):
            source = advisor_action_space(advisor)
            if source is None:
                continue
            mapping = action_rescaling(source, action_space, who=f"advisor {advisor.name!r}")
            if mapping is not None:
                scale[k], offset[k] = mapping
                any_rescaled = True
        return (scale, offset) if any_rescaled else (None, None)

    # ------------------------------------------------------------------ public API
    @property
    def num_advisors(self) -> int:
        """``K``, the number of advisors (the random one included)."""
        return len(self.advisors)

    @property
    def committed_advisor(self) -> int | None:
        """Index of the advisor being followed, or ``None``."""
        return self._committed

    @property
    def commitment_left(self) -> int:
        """Steps the current commitment will still override the agent."""
        return self._steps_left

    @property
    def advice(self) -> NDArray[np.float32]:
        """The advice for the latest observation (a copy of ``info["advice"]``)."""
        return self._advice.copy()

    def advisor_index(self, advisor: int | str) -> int:
        """Return the index of an advisor given by index or name."""
        if isinstance(advisor, str):
            try:
                return self.advisor_names.index(advisor)
            except ValueError:
                raise ValueError(
                    f"no advisor named {advisor!r}; the library has {list(self.advisor_names)}"
                ) from None
        if isinstance(advisor, bool) or not isinstance(advisor, (int, np.integer)):
            raise TypeError(f"an advisor is given by index or name, got {advisor!r}")
        if not 0 <= advisor < self.num_advisors:
            raise ValueError(
                f"advisor index {advisor} out of range: the library has {self.num_advisors} "
                f"advisors {list(self.advisor_names)}"
            )
        return int(advisor)

    def commit(self, advisor: int | str) -> None:
        """Follow ``advisor`` for the next :attr:`commitment` steps, the coming one included.

        A new call replaces the current commitment.

        Raises:
            ValueError: for an unknown advisor, or one masked at the current observation.
        """
        k = self.advisor_index(advisor)
        if not self._valid[k]:
            raise ValueError(
                f"cannot commit to advisor {self.advisor_names[k]!r}: its advice for the current "
                "observation failed and is masked"
            )
        self._committed = k
        self._steps_left = self.commitment

    def cancel_commitment(self) -> None:
        """End the current commitment, if any: the agent acts from the next step."""
        self._committed = None
        self._steps_left = 0

    @property
    def pending_commitment(self) -> int:
        """The committed advisor's index, or -1; setting it commits (-1 cancels, None keeps).

        This setter is what :func:`request_commitments` uses through a vector env's
        ``set_attr``.
        """
        return AGENT if self._committed is None else self._committed

    @pending_commitment.setter
    def pending_commitment(self, advisor: int | str | None) -> None:
        if advisor is None:
            return
        if not isinstance(advisor, str) and advisor == AGENT:
            self.cancel_commitment()
        else:
            self.commit(advisor)

    def follow_counts(self) -> dict[str, int]:
        """Steps each advisor acted and the agent acted (key ``"agent"``), since construction."""
        counts = {
            name: int(c) for name, c in zip(self.advisor_names, self.act_counts, strict=False)
        }
        counts["agent"] = int(self.act_counts[-1])
        return counts

    def reset_counts(self) -> None:
        """Set :attr:`act_counts` and :attr:`failure_counts` to zero."""
        self.act_counts[:] = 0
        self.failure_counts[:] = 0

    # ------------------------------------------------------------------ gym API
    def reset(
        self, *, seed: int | None = None, options: dict[str, Any] | None = None
    ) -> tuple[ObsType, dict[str, Any]]:
        """Reset the env and the commitment; with a seed, seed the stochastic advisors too."""
        if seed is not None:
            children = np.random.SeedSequence(seed).spawn(len(self.advisors))
            for advisor, child in zip(self.advisors, children, strict=True):
                seeder = getattr(advisor, "seed", None)
                if callable(seeder):
                    seeder(int(child.generate_state(1, dtype=np.uint32)[0]))
        obs, info = self.env.reset(seed=seed, options=options)
        self.cancel_commitment()
        self._compute_advice(obs)
        info["advice"] = self._advice
        info["advice_valid"] = self._valid
        info["commitment_left"] = 0
        return obs, info

    def step(self, action: ActType) -> tuple[ObsType, SupportsFloat, bool, bool, dict[str, Any]]:
        """Step with the agent's action, or with the committed advisor's advice."""
        committed = self._committed
        if committed is None:
            executed: Any = action
            acted_by = AGENT
        else:
            executed = self._advice[committed].copy()
            acted_by = committed
            self._steps_left -= 1
            if self._steps_left <= 0:
                self._committed = None
        obs, reward, terminated, truncated, info = self.env.step(executed)
        self.act_counts[acted_by] += 1
        if terminated or truncated:
            self.cancel_commitment()
        self._compute_advice(obs)
        info["advice"] = self._advice  # a fresh array each step, never written to again
        info["advice_valid"] = self._valid
        info["commitment_left"] = self._steps_left
        info["executed_action"] = np.asarray(executed, dtype=np.float32)
        info["acted_by"] = acted_by
        return obs, reward, terminated, truncated, info

    # ------------------------------------------------------------------ advice
    def _compute_advice(self, obs: Any) -> None:
        """Evaluate every advisor on ``obs`` into ``self._advice`` (and ``self._valid``).

        The fast path is a handful of numpy calls: each stack of MLPs is one product per
        layer, and one finiteness test covers the whole advice array. Failures are sorted
        out afterwards, so a healthy library pays nothing for the checks.
        """
        if isinstance(obs, dict):
            batch: Any = {key: np.asarray(value)[None] for key, value in obs.items()}
        else:
            batch = np.asarray(obs)[None]
        advice = np.empty_like(self._advice)
        failures: list[tuple[int, str, Any, BaseException | None]] = []
        for rows, indices, evaluator in self._groups:
            if isinstance(evaluator, MLPStack):
                try:
                    advice[rows] = evaluator(batch).reshape(len(indices), *self._action_shape)
                except Exception:  # find which member fails, one at a time
                    for k in indices:
                        self._evaluate_one(k, batch, advice, failures)
            else:
                self._evaluate_one(rows, batch, advice, failures)
        if not math.isfinite(advice.sum()):  # one cheap test; the exact one only on failure
            failed = {k for k, *_ in failures}
            finite = np.isfinite(advice.reshape(len(advice), -1)).all(axis=1)
            failures += [
                (int(k), "non-finite values", advice[k].copy(), None)
                for k in np.flatnonzero(~finite)
                if int(k) not in failed
            ]
        valid = self._all_valid.copy()  # infos must not share objects across steps
        for k, problem, value, cause in sorted(failures, key=lambda f: f[0]):
            self._fail(k, batch, problem, value, cause)
            advice[k] = self._neutral
            valid[k] = False
        if self._scale is not None and self._offset is not None:
            advice *= self._scale
            advice += self._offset
        if self._needs_clip:
            np.maximum(advice, self._low, out=advice)
            np.minimum(advice, self._high, out=advice)
        self._advice = advice
        self._valid = valid
        if self._committed is not None and not valid[self._committed]:
            self.cancel_commitment()

    def _evaluate_one(
        self,
        k: int,
        batch: Any,
        advice: NDArray[np.float32],
        failures: list[tuple[int, str, Any, BaseException | None]],
    ) -> None:
        """Evaluate advisor ``k`` into ``advice[k]``, or record why it failed."""
        try:
            out = np.asarray(self.advisors[k](batch))
        except Exception as exc:
            failures.append((k, f"raised {type(exc).__name__}: {exc}", None, exc))
            return
        if out.shape != self._batch_of_one:
            failures.append(
                (k, f"an array of shape {out.shape}, expected {self._batch_of_one}", None, None)
            )
            return
        try:
            advice[k] = out[0]
        except (TypeError, ValueError) as exc:
            failures.append((k, f"values of dtype {out.dtype}", None, exc))

    def _fail(
        self, k: int, batch: Any, problem: str, value: Any, cause: BaseException | None
    ) -> None:
        """Raise an :class:`AdvisorError` for advisor ``k``, or count and warn (mask policy)."""
        name = self.advisor_names[k]
        shape = (
            {key: np.shape(v) for key, v in batch.items()}
            if isinstance(batch, dict)
            else np.shape(batch)
        )
        shown = "" if value is None else f" ({np.array2string(np.asarray(value), threshold=8)})"
        message = (
            f"advisor {name!r} (index {k}) returned {problem}{shown} for an observation batch of "
            f"shape {shape}"
        )
        if self.on_advisor_error == "raise":
            raise AdvisorError(message, advisor=name, index=k) from cause
        self.failure_counts[k] += 1
        if not self._warned[k]:
            self._warned[k] = True
            warnings.warn(f"{message}; masking it (on_advisor_error='mask')", stacklevel=3)


def _within_bounds(advisor: Advisor, action_space: spaces.Box) -> bool:
    """Whether ``advisor``'s outputs provably lie in ``action_space`` without clipping."""
    if isinstance(advisor, RandomAdvisor):
        return advisor.action_space == action_space
    if isinstance(advisor, MLPAdvisor) and advisor_action_space(advisor) is None:
        squashed = {"tanh": -1.0, "sigmoid": 0.0}.get(advisor.output_activation)
        return squashed is not None and bool(
            np.all(action_space.low <= squashed) and np.all(action_space.high >= 1.0)
        )
    return False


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


def request_commitments(
    envs: gym.vector.SyncVectorEnv | gym.vector.AsyncVectorEnv,
    advisors: Sequence[int | str | None],
) -> None:
    """Commit each sub-environment of a vector env of :class:`GuidedEnv` to an advisor.

    Works with ``SyncVectorEnv`` and ``AsyncVectorEnv`` alike (through ``set_attr``).

    Args:
        envs: a vector env whose sub-environments are (wrapped) :class:`GuidedEnv`.
        advisors: one entry per sub-environment: an advisor index or name to commit to,
            :data:`AGENT` (-1) to cancel that env's commitment, or ``None`` to leave it as is.

    Example:
        >>> import gymnasium as gym
        >>> import numpy as np
        >>> from advice_gym import CallableAdvisor, GuidedEnv
        >>> idle = CallableAdvisor(lambda obs: np.zeros((len(obs), 3)), name="idle")
        >>> envs = gym.vector.SyncVectorEnv(
        ...     [lambda: GuidedEnv(gym.make("Hopper-v5"), [idle]) for _ in range(2)])
        >>> _ = envs.reset(seed=0)
        >>> request_commitments(envs, ["idle", None])
        >>> _, _, _, _, info = envs.step(envs.action_space.sample())
        >>> info["acted_by"].tolist()
        [0, -1]
    """
    if len(advisors) != envs.num_envs:
        raise ValueError(
            f"request_commitments: got {len(advisors)} entries for {envs.num_envs} environments"
        )
    envs.set_attr("pending_commitment", list(advisors))
