"""The `GuidedEnv` wrapper: a library of advisors, their advice in ``info``, commitment."""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any, Literal, SupportsFloat

import gymnasium as gym
import numpy as np
from gymnasium import spaces
from gymnasium.core import ActType, ObsType
from numpy.typing import NDArray

from advice_gym.advisors.base import Advisor
from advice_gym.advisors.library import AdvisorLibrary
from advice_gym.advisors.random import RandomAdvisor

__all__ = ["GuidedEnv", "AGENT", "NO_ACTION", "request_commitments"]

AGENT = -1
"""The value of ``info["acted_by"]`` when the agent's own action was executed."""

NO_ACTION = -2
"""The value of ``info["acted_by"]`` in the info of a reset: no action was executed (its
``info["executed_action"]`` is all NaN). Vector envs hand such infos out on autoreset steps."""


class GuidedEnv(gym.Wrapper[ObsType, ActType, ObsType, ActType], gym.utils.RecordConstructorArgs):
    """Expose what a library of advisor policies would do, and follow one on request.

    The observation and action spaces are those of ``env``. After `reset` and after
    every `step`, the info dict holds the advice for the observation just returned:

    * ``info["advice"]``: float32 array ``(K, *action_shape)``, one row per advisor in the
      order of `advisor_names`, clipped to the action space;
    * ``info["advice_valid"]``: bool array ``(K,)``, false for an advisor masked at this step
      (only with ``on_advisor_error="mask"``);
    * ``info["commitment_left"]``: steps the current commitment still overrides the agent.

    * ``info["executed_action"]``: float32 array, the action the environment received (all NaN
      after a reset, when none was);
    * ``info["acted_by"]``: the advisor index whose action was executed, `AGENT` (-1)
      for the agent's own action, or `NO_ACTION` (-2) after a reset. Counting the
      values ``>= -1`` over a run (vector autoresets included) gives `act_counts`.

    What advice means when an advisor's source task has other action bounds than ``env``, and
    how advisors are evaluated, is the business of
    `AdvisorLibrary` (`library`).

    **Commitment** (LEA, sec. 3.8): `commit` makes the wrapper execute advisor ``k``'s
    advice, in place of the agent's action, for the next ``commitment`` steps (the current
    one included). It ends early with the episode. An agent that never commits is never
    overridden. `act_counts` counts who acted.

    Args:
        env: the environment, with a ``Box`` action space.
        advisors: the advisor library (a list, possibly empty when the random advisor is
            added), in the order of the ``advice`` rows.
        commitment: length ``C`` of a commitment, in steps (paper: 5).
        random_advisor: append a `RandomAdvisor` named
            ``"random"`` (the paper adds one, sec. 3.6); its draws follow ``reset(seed=...)``.
        on_advisor_error: ``"raise"`` stops on an advisor that raises or returns a wrong shape,
            NaN or inf, with an `AdvisorError`; ``"mask"`` marks it
            invalid for that step instead (its row is the middle of the action space), warns
            once, and counts it in `failure_counts`.

    Examples:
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
        if isinstance(advisors, Advisor) or not isinstance(advisors, Sequence):
            name = getattr(advisors, "name", None)
            raise ValueError(
                "GuidedEnv takes a list of advisors, got one "
                f"{type(advisors).__name__}" + (f" ({name!r})" if name else "") + ": pass [advisor]"
            )
        library = list(advisors)
        if not library and not random_advisor:
            raise ValueError(
                "GuidedEnv needs at least one advisor: with random_advisor=False, an empty "
                "library would offer no advice"
            )
        if random_advisor:
            library.append(RandomAdvisor(action_space, name="random"))
        self.library = AdvisorLibrary(library, action_space, on_error=on_advisor_error)
        """Evaluates the advisors: ``advice, valid = library(observations)``."""
        self.advisors: tuple[Advisor, ...] = self.library.advisors
        self.advisor_names: tuple[str, ...] = self.library.names
        self.commitment = int(commitment)
        self.on_advisor_error = on_advisor_error

        n = len(library)
        self.act_counts: NDArray[np.int64] = np.zeros(n + 1, dtype=np.int64)
        """Steps each advisor acted (first K entries) and the agent acted (last entry)."""
        self._committed: int | None = None
        self._steps_left = 0
        self._advice = np.zeros((n, *action_space.shape), dtype=np.float32)
        self._valid = np.ones(n, dtype=bool)
        self._no_action = np.full(action_space.shape, np.nan, dtype=np.float32)
        self._has_advice = False  # set by the first reset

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
    def failure_counts(self) -> NDArray[np.int64]:
        """Steps each advisor failed and was masked (``on_advisor_error="mask"``)."""
        return self.library.failure_counts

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

    def commit(self, advisor: int | str, steps: int | None = None) -> None:
        """Follow ``advisor`` for the next `commitment` steps (or ``steps``), the coming one
        included.

        A new call replaces the current commitment; `AGENT` (-1) cancels it, as in
        `request_commitments`.

        Raises:
            ValueError: before the first `reset` (there is no advice to follow yet), for an
                unknown advisor, for one masked at the current observation, or for
                ``steps`` below 1.
        """
        if steps is not None and (isinstance(steps, bool) or int(steps) != steps or steps < 1):
            raise ValueError(f"commit: steps must be an integer >= 1, got {steps!r}")
        if not self._has_advice:
            raise ValueError("commit() before reset(): there is no advice to follow yet")
        if not isinstance(advisor, (str, bool)) and advisor == AGENT:
            self.cancel_commitment()
            return
        k = self.advisor_index(advisor)
        if not self._valid[k]:
            raise ValueError(
                f"cannot commit to advisor {self.advisor_names[k]!r}: its advice for the current "
                "observation failed and is masked"
            )
        self._committed = k
        self._steps_left = self.commitment if steps is None else int(steps)

    def cancel_commitment(self) -> None:
        """End the current commitment, if any: the agent acts from the next step."""
        self._committed = None
        self._steps_left = 0

    @property
    def pending_commitment(self) -> int:
        """The committed advisor's index, or -1; setting it commits (-1 cancels, None keeps).

        This setter is what `request_commitments` uses through a vector env's
        ``set_attr``.
        """
        return AGENT if self._committed is None else self._committed

    @pending_commitment.setter
    def pending_commitment(self, advisor: int | str | None) -> None:
        if advisor is None:
            return
        self.commit(advisor)

    def follow_counts(self) -> dict[str, int]:
        """Steps each advisor acted and the agent acted (key ``"agent"``), since construction."""
        counts = {
            name: int(c) for name, c in zip(self.advisor_names, self.act_counts, strict=False)
        }
        counts["agent"] = int(self.act_counts[-1])
        return counts

    def reset_counts(self) -> None:
        """Set `act_counts` and `failure_counts` to zero."""
        self.act_counts[:] = 0
        self.failure_counts[:] = 0

    # ------------------------------------------------------------------ gym API
    def reset(
        self, *, seed: int | None = None, options: dict[str, Any] | None = None
    ) -> tuple[ObsType, dict[str, Any]]:
        """Reset the env and the commitment; with a seed, seed the stochastic advisors too."""
        if seed is not None:
            self.library.seed(seed)
        obs, info = self.env.reset(seed=seed, options=options)
        self.cancel_commitment()
        self._compute_advice(obs)
        info["advice"] = self._advice
        info["advice_valid"] = self._valid
        info["commitment_left"] = 0
        info["executed_action"] = self._no_action.copy()
        info["acted_by"] = NO_ACTION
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
        """Evaluate the library on ``obs`` into ``self._advice`` and ``self._valid``."""
        if isinstance(obs, dict):
            batch: Any = {key: np.asarray(value)[None] for key, value in obs.items()}
        else:
            batch = np.asarray(obs)[None]
        advice, valid = self.library(batch)
        self._advice = advice[0]  # fresh arrays each step, never written to again
        self._valid = valid[0]
        self._has_advice = True
        if self._committed is not None and not self._valid[self._committed]:
            self.cancel_commitment()


def request_commitments(
    envs: Any,
    advisors: Sequence[int | str | None],
) -> None:
    """Commit each sub-environment of a vector env of `GuidedEnv` to an advisor.

    Works with Gymnasium's ``SyncVectorEnv`` and ``AsyncVectorEnv`` and with
    Stable-Baselines3's ``VecEnv`` alike (through their ``set_attr``).

    Args:
        envs: a Gymnasium vector env or an SB3 ``VecEnv`` whose sub-environments are
            (wrapped) `GuidedEnv`.
        advisors: one entry per sub-environment: an advisor index or name to commit to,
            `AGENT` (-1) to cancel that env's commitment, or ``None`` to leave it as is.

    Examples:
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
    if isinstance(envs, (gym.vector.VectorEnv, gym.vector.VectorWrapper)):
        envs.set_attr("pending_commitment", list(advisors))  # type: ignore[union-attr,attr-defined]
    else:  # Stable-Baselines3's VecEnv: set_attr gives one value to the indexed envs
        for index, advisor in enumerate(advisors):
            envs.set_attr("pending_commitment", advisor, indices=[index])
