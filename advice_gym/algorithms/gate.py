"""A gate on whole advisors: stop consulting an advisor whose measured worth stays below the
student's, and reopen it when that changes.

Every step after the warm-up belongs to a *segment*: the steps one advisor was followed in a
row (a commitment), or up to ``C`` steps of the student's own. When a segment ends, its worth
is the advantage it earned over the student's own value of where it started::

    A = sum_i gamma^i r_i + gamma^n (1 - terminated) V(s_end) - V(s_start)

with ``V(s) = Q'(s, mu'(s))``, the target critic at the target actor's action: the same critic
that picks the advice. For the student's own segments ``A`` is about 0 when the critic is
right; an advisor that helps earns more than the student's segments, one that misleads earns
less. Each actor keeps the worth of its last ``window`` segments. An advisor is *closed* when
both it and the student have ``min_segments`` segments and the upper end of its interval
(mean + z standard errors) lies below the lower end of the student's. A closed advisor's
advice stays on offer with probability ``probe`` at a consultation, so that new segments can
reopen it.

The gate masks the advice that the acting rule may pick (``info["advice_valid"]``); it leaves
the stored transitions, and so LEA-V's Bellman target, as they are.
"""

from __future__ import annotations

from collections import deque
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import NDArray

from advice_gym.algorithms.common.config import GateConfig
from advice_gym.algorithms.td3 import TD3
from advice_gym.guided_env import AGENT

__all__ = ["AdvisorGate", "Worth", "student_value"]


def student_value(agent: TD3) -> Callable[[NDArray[Any]], NDArray[Any]]:
    """The gate's ``V``: ``V(s) = Q'(s, mu'(s))`` of a few states, the target critic at the
    target actor's action of ``agent``."""

    def value(states: NDArray[Any]) -> NDArray[Any]:
        actions = np.stack([agent.policy_mean(s, "target") for s in states])
        return agent.first_critic_values(states, actions, "target")

    return value


@dataclass(frozen=True)
class Worth:
    """One actor's recent segments: their mean advantage and its standard error."""

    mean: float
    stderr: float
    count: int

    def interval(self, z: float) -> tuple[float, float]:
        """``mean -+ z * stderr``."""
        return self.mean - z * self.stderr, self.mean + z * self.stderr


class _Segment:
    def __init__(self, actor: int, start: NDArray[Any]) -> None:
        self.actor, self.start = actor, np.array(start, dtype=np.float32)
        self.discounted, self.steps = 0.0, 0


class AdvisorGate:
    """The gate of one run's advisors.

    Args:
        names: the advisors' names, in the library's order.
        config: the gate's settings (`GateConfig`).
        gamma: the discount of the segments' returns.
        value: ``V(states (M, O)) -> (M,)``, the student's value of states.

    Examples:
        >>> from advice_gym.algorithms.common.config import GateConfig
        >>> gate = AdvisorGate(["bad"], GateConfig(window=20, min_segments=3), 0.9,
        ...                    value=lambda states: np.zeros(len(states)))
        >>> s = np.zeros(2)
        >>> for reward in (-1.0, -1.2, -0.9, -1.1):  # one-step segments of the advisor...
        ...     gate.observe(s, 0, reward, s, terminated=True, truncated=False, student_steps=1)
        >>> for reward in (0.1, -0.1, 0.0, 0.05):  # ... and of the student
        ...     gate.observe(s, AGENT, reward, s, terminated=True, truncated=False, student_steps=1)
        >>> gate.open_mask().tolist()
        [False]
    """

    def __init__(
        self,
        names: list[str],
        config: GateConfig,
        gamma: float,
        value: Callable[[NDArray[Any]], NDArray[Any]],
    ) -> None:
        self.names, self.config, self.gamma, self.value = list(names), config, gamma, value
        self.worths: list[deque[float]] = [
            deque(maxlen=config.window) for _ in range(len(names) + 1)
        ]
        self._segment: _Segment | None = None
        self.closed_steps = np.zeros(len(names), dtype=np.int64)  # steps closed, this window
        self._open = np.ones(len(names), dtype=bool)

    # ---------------------------------------------------------------- the measurements
    def _slot(self, actor: int) -> int:
        return len(self.names) if actor == AGENT else actor

    def observe(
        self,
        obs: NDArray[Any],
        actor: int,
        reward: float,
        next_obs: NDArray[Any],
        *,
        terminated: bool,
        truncated: bool,
        student_steps: int,
    ) -> None:
        """Account one environment step: who acted (an advisor's index or `AGENT`), from
        ``obs`` to ``next_obs`` with ``reward``; the student's segments last ``student_steps``."""
        segment = self._segment
        if segment is not None and (
            segment.actor != actor or (actor == AGENT and segment.steps >= student_steps)
        ):
            self._close(segment, obs, terminated=False)
            segment = None
        if segment is None:
            segment = self._segment = _Segment(actor, obs)
        segment.discounted += self.gamma**segment.steps * float(reward)
        segment.steps += 1
        if terminated or truncated:
            self._close(segment, next_obs, terminated=terminated)
        self.closed_steps += ~self._open

    def _close(self, segment: _Segment, end: NDArray[Any], *, terminated: bool) -> None:
        states = np.stack([segment.start, np.asarray(end, dtype=np.float32)])
        start_value, end_value = (float(v) for v in self.value(states))
        tail = 0.0 if terminated else self.gamma**segment.steps * end_value
        self.worths[self._slot(segment.actor)].append(segment.discounted + tail - start_value)
        self._segment = None
        self._open = self._decide()

    def recent(self, actor: int) -> NDArray[np.float64]:
        """The worths of the last ``window`` segments of an advisor (its index) or of the
        student (`AGENT`), oldest first."""
        return np.asarray(self.worths[self._slot(actor)], dtype=np.float64)

    def worth(self, actor: int) -> Worth | None:
        """The recent worth of an advisor (its index) or of the student (`AGENT`), once it has
        two segments."""
        values = self.recent(actor)
        if len(values) < 2:
            return None
        return Worth(
            float(values.mean()), float(values.std(ddof=1) / np.sqrt(len(values))), len(values)
        )

    def _decide(self) -> NDArray[np.bool_]:
        config = self.config
        student = self.worth(AGENT)
        is_open = np.ones(len(self.names), dtype=bool)
        if student is None or student.count < config.min_segments:
            return is_open
        student_low = student.interval(config.z)[0]
        for k in range(len(self.names)):
            worth = self.worth(k)
            if worth is not None and worth.count >= config.min_segments:
                is_open[k] = worth.interval(config.z)[1] >= student_low
        return is_open

    # ---------------------------------------------------------------- the gate itself
    def open_mask(self) -> NDArray[np.bool_]:
        """Which advisors are open now."""
        return self._open.copy()

    def offered(self, valid: NDArray[np.bool_], rng: np.random.Generator) -> NDArray[np.bool_]:
        """The advice a consultation may pick: ``valid`` and open, or closed but probed
        (one draw of ``rng`` per closed advisor)."""
        offered = np.asarray(valid, dtype=bool) & self._open
        for k in np.flatnonzero(~self._open):
            offered[k] = bool(valid[k]) and rng.random() < self.config.probe
        return offered

    def masked_info(self, info: dict[str, Any], rng: np.random.Generator) -> dict[str, Any]:
        """``info`` with ``advice_valid`` narrowed to what the gate offers (a copy)."""
        if self._open.all():
            return info
        return {**info, "advice_valid": self.offered(info["advice_valid"], rng)}

    def evaluation_info(self, info: dict[str, Any]) -> dict[str, Any]:
        """``info`` with the closed advisors masked, and no probes (a copy): what the guided
        policy's evaluation offers."""
        return {**info, "advice_valid": np.asarray(info["advice_valid"], dtype=bool) & self._open}

    # ---------------------------------------------------------------- metrics and checkpoints
    def window_metrics(self, steps: int) -> dict[str, float]:
        """The gate's columns of a metrics row, then a new window.

        Per advisor: ``gated_<name>``, the share of this window's ``steps`` it was closed;
        ``worth_<name>``, its recent mean advantage less the student's; and the inputs of the
        decision as it stands now, ``gate_segments_<name>`` (its segments in the window) and
        ``gate_upper_<name>`` (the upper end of its interval). For the student,
        ``gate_segments_student`` and ``gate_lower_student``. An advisor is closed when both
        counts reach ``min_segments`` and its upper end lies below the student's lower end.

        Examples:
            >>> from advice_gym.algorithms.common.config import GateConfig
            >>> gate = AdvisorGate(["bad"], GateConfig(min_segments=2), 0.9,
            ...                    value=lambda states: np.zeros(len(states)))
            >>> s = np.zeros(2)
            >>> for actor, reward in ((0, -1.0), (0, -1.2), (AGENT, 0.1), (AGENT, 0.0)):
            ...     gate.observe(s, actor, reward, s, terminated=True, truncated=False,
            ...                  student_steps=1)
            >>> row = gate.window_metrics(steps=4)
            >>> row["gate_segments_bad"], row["gate_upper_bad"], row["gate_lower_student"]
            (2, -0.904, -0.048)
            >>> row["gated_bad"]  # closed after the student's second segment: 1 step of 4
            0.25
        """
        row: dict[str, float] = {}
        student = self.worth(AGENT)
        z = self.config.z
        for k, name in enumerate(self.names):
            row[f"gated_{name}"] = round(float(self.closed_steps[k]) / max(steps, 1), 4)
            worth = self.worth(k)
            if worth is not None and student is not None:
                row[f"worth_{name}"] = round(worth.mean - student.mean, 4)
            row[f"gate_segments_{name}"] = len(self.recent(k))
            if worth is not None:
                row[f"gate_upper_{name}"] = round(worth.interval(z)[1], 4)
        row["gate_segments_student"] = len(self.recent(AGENT))
        if student is not None:
            row["gate_lower_student"] = round(student.interval(z)[0], 4)
        self.closed_steps[:] = 0
        return row

    def state_dict(self) -> dict[str, Any]:
        """Everything a resumed run needs to gate exactly as an uninterrupted one."""
        segment = self._segment
        return {
            "worths": [list(d) for d in self.worths],
            "segment": None
            if segment is None
            else [segment.actor, segment.start, segment.discounted, segment.steps],
            "closed_steps": self.closed_steps.copy(),
            "open": self._open.copy(),
        }

    def load_state_dict(self, state: dict[str, Any]) -> None:
        """Restore `state_dict`'s output."""
        for d, values in zip(self.worths, state["worths"], strict=True):
            d.clear()
            d.extend(float(v) for v in values)
        segment = state["segment"]
        self._segment = None
        if segment is not None:
            self._segment = _Segment(int(segment[0]), np.asarray(segment[1]))
            self._segment.discounted, self._segment.steps = float(segment[2]), int(segment[3])
        self.closed_steps = np.asarray(state["closed_steps"], dtype=np.int64).copy()
        self._open = np.asarray(state["open"], dtype=bool).copy()
