"""Advice for every sub-env of a vector env in one batched evaluation of the library.

`GuidedVectorEnv` is the vector counterpart of `GuidedEnv`: it wraps
a Gymnasium vector env of plain envs, evaluates the whole library on the ``N`` observations at
once (one stacked product per layer for the MLP advisors), and keeps the commitment of each
sub-env. Its info keys are those of the per-env path, batched: ``advice (N, K, *A)``,
``advice_valid (N, K)``, ``commitment_left (N,)``, ``executed_action (N, *A)`` and
``acted_by (N,)``, each with its ``_key`` mask.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any, Literal

import gymnasium as gym
import numpy as np
from gymnasium import spaces
from gymnasium.vector import AutoresetMode
from numpy.typing import NDArray

from advice_gym.advisors.base import Advisor
from advice_gym.advisors.library import AdvisorLibrary
from advice_gym.advisors.random import RandomAdvisor
from advice_gym.guided_env import AGENT, NO_ACTION

__all__ = ["GuidedVectorEnv"]

_KEYS = ("advice", "advice_valid", "commitment_left", "executed_action", "acted_by")


class GuidedVectorEnv(gym.vector.VectorWrapper):
    """Expose a library's advice for all ``N`` sub-envs, and follow advisors per sub-env.

    Args:
        env: a vector env (``SyncVectorEnv``, ``AsyncVectorEnv``) with a ``Box`` action space,
            in ``NEXT_STEP`` or ``SAME_STEP`` autoreset mode.
        advisors: the library, in the order of the ``advice`` rows.
        commitment: ``C``, the steps a commitment lasts (the current one included).
        random_advisor: append a random advisor named ``"random"``.
        on_advisor_error: ``"raise"`` or ``"mask"``, as in `GuidedEnv`.

    Examples:
        >>> import gymnasium as gym
        >>> import numpy as np
        >>> from advice_gym import CallableAdvisor
        >>> idle = CallableAdvisor(lambda obs: np.zeros((len(obs), 3)), name="idle")
        >>> envs = GuidedVectorEnv(gym.make_vec("Hopper-v5", num_envs=4), [idle])
        >>> obs, info = envs.reset(seed=0)
        >>> info["advice"].shape
        (4, 2, 3)
        >>> envs.commit([0, 2], "idle")
        >>> _, _, _, _, info = envs.step(envs.action_space.sample())
        >>> info["acted_by"].tolist()
        [0, -1, 0, -1]
    """

    def __init__(
        self,
        env: gym.vector.VectorEnv,
        advisors: Sequence[Advisor],
        *,
        commitment: int = 5,
        random_advisor: bool = True,
        on_advisor_error: Literal["raise", "mask"] = "raise",
    ) -> None:
        super().__init__(env)
        space = env.single_action_space
        if not isinstance(space, spaces.Box):
            raise ValueError(
                f"GuidedVectorEnv needs a Box action space, got {type(space).__name__}"
            )
        if isinstance(commitment, bool) or not isinstance(commitment, int) or commitment < 1:
            raise ValueError(f"commitment must be an integer >= 1, got {commitment!r}")
        mode = env.metadata.get("autoreset_mode", AutoresetMode.NEXT_STEP)
        if mode not in (AutoresetMode.NEXT_STEP, AutoresetMode.SAME_STEP):
            raise ValueError(f"GuidedVectorEnv supports NEXT_STEP and SAME_STEP, not {mode}")
        if isinstance(advisors, Advisor) or not isinstance(advisors, Sequence):
            raise ValueError(
                f"GuidedVectorEnv takes a list of advisors, got one {type(advisors).__name__}: "
                "pass [advisor]"
            )
        library = list(advisors)
        if not library and not random_advisor:
            raise ValueError(
                "GuidedVectorEnv needs at least one advisor: with random_advisor=False, an "
                "empty library would offer no advice"
            )
        if random_advisor:
            library.append(RandomAdvisor(space, name="random"))
        self.library = AdvisorLibrary(library, space, on_error=on_advisor_error)
        self.advisor_names = self.library.names
        self.commitment = commitment
        self.autoreset_mode = mode
        n, k = self.num_envs, len(library)
        self.act_counts: NDArray[np.int64] = np.zeros((n, k + 1), dtype=np.int64)
        """Steps each advisor (first K columns) and the agent (last) acted, per sub-env."""
        self._committed = np.full(n, AGENT, dtype=np.int64)
        self._left = np.zeros(n, dtype=np.int64)
        self._advice = np.zeros((n, k, *space.shape), dtype=np.float32)
        self._valid = np.ones((n, k), dtype=bool)
        self._autoreset = np.zeros(n, dtype=bool)  # NEXT_STEP: the next step only resets

    @property
    def num_advisors(self) -> int:
        """``K``, the number of advisors (the random one included)."""
        return len(self.library)

    def commit(self, envs: Sequence[int] | NDArray[np.integer[Any]], advisor: int | str) -> None:
        """Make the sub-envs ``envs`` follow ``advisor`` for the next ``C`` steps."""
        k = self.advisor_names.index(advisor) if isinstance(advisor, str) else int(advisor)
        if not 0 <= k < self.num_advisors:
            raise ValueError(f"advisor index {k} out of range: the library has {self.num_advisors}")
        index = np.asarray(envs, dtype=np.int64)
        if not self._valid[index, k].all():
            raise ValueError(
                f"advisor {self.advisor_names[k]!r} is masked in some of {list(index)}"
            )
        self._committed[index] = k
        self._left[index] = self.commitment

    def cancel_commitment(self, envs: Sequence[int] | NDArray[np.integer[Any]]) -> None:
        """End the commitments of the sub-envs ``envs``."""
        index = np.asarray(envs, dtype=np.int64)
        self._committed[index] = AGENT
        self._left[index] = 0

    def reset(
        self, *, seed: int | list[int] | None = None, options: dict[str, Any] | None = None
    ) -> tuple[Any, dict[str, Any]]:
        """Reset every sub-env and its commitment; a seed also seeds the stochastic advisors."""
        if seed is not None:
            self.library.seed(seed if isinstance(seed, int) else int(seed[0]))
        obs, info = self.env.reset(seed=seed, options=options)  # type: ignore[arg-type]
        self._committed[:] = AGENT
        self._left[:] = 0
        self._autoreset[:] = False
        self._evaluate(obs)
        no_action = np.full((self.num_envs, *self._advice.shape[2:]), np.nan, np.float32)
        acted = np.full(self.num_envs, NO_ACTION, dtype=np.int64)
        return obs, self._with_advice(info, no_action, acted)

    def step(self, actions: Any) -> tuple[Any, Any, Any, Any, dict[str, Any]]:
        """Step, executing the committed advisors' advice in their sub-envs."""
        executed = np.array(actions, dtype=np.float32, copy=True)
        rows = np.flatnonzero(self._committed >= 0)
        executed[rows] = self._advice[rows, self._committed[rows]]
        acted = self._committed.copy()
        resetting = self._autoreset.copy()
        self._left[rows] -= 1
        finished = rows[self._left[rows] <= 0]
        self._committed[finished] = AGENT
        obs, rewards, terminated, truncated, info = self.env.step(executed)
        done = np.logical_or(terminated, truncated)
        counted = ~resetting
        np.add.at(self.act_counts, (np.flatnonzero(counted), acted[counted]), 1)
        acted[resetting] = NO_ACTION
        executed[resetting] = np.nan
        self.cancel_commitment(np.flatnonzero(done | resetting))
        if self.autoreset_mode == AutoresetMode.SAME_STEP and done.any():
            final = info["final_obs"]
            finals = np.flatnonzero(done)
            first = final[finals[0]]
            batch = (
                {key: np.stack([final[i][key] for i in finals]) for key in first}
                if isinstance(first, dict)
                else np.stack([final[i] for i in finals])
            )
            advice, valid = self.library(batch)
            sub = info["final_info"]
            for key, value in (
                ("advice", advice),
                ("advice_valid", valid),
                ("commitment_left", np.zeros(len(finals), np.int64)),
                ("executed_action", executed[finals]),
                ("acted_by", acted[finals]),
            ):
                full = np.zeros((self.num_envs, *value.shape[1:]), value.dtype)
                full[finals] = value
                sub[key], sub[f"_{key}"] = full, done.copy()
            executed[finals] = np.nan  # what is returned in their place is the reset's
            acted[finals] = NO_ACTION
        if self.autoreset_mode == AutoresetMode.NEXT_STEP:
            self._autoreset = done
        self._evaluate(obs)
        return obs, rewards, terminated, truncated, self._with_advice(info, executed, acted)

    def _evaluate(self, obs: Any) -> None:
        self._advice, self._valid = self.library(obs)
        invalid = (self._committed >= 0) & ~self._valid[
            np.arange(self.num_envs), np.maximum(self._committed, 0)
        ]
        self.cancel_commitment(np.flatnonzero(invalid))

    def _with_advice(
        self, info: dict[str, Any], executed: NDArray[np.float32], acted: NDArray[np.int64]
    ) -> dict[str, Any]:
        everywhere = np.ones(self.num_envs, dtype=bool)
        for key, value in zip(
            _KEYS, (self._advice, self._valid, self._left.copy(), executed, acted), strict=True
        ):
            info[key], info[f"_{key}"] = value, everywhere
        return info
