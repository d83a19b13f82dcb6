"""Eq. 5's choices beside what the candidates return: how often the critic picks the best one.

At states the student visits on its own, LEA-V's critic ranks the candidates (each advisor's
advice and the student's own action) by ``Q(s, a)`` and follows the best. This check replays
every candidate from the same simulator state: the candidate acts for ``commitment`` steps (an
advisor: its own advice at each of them, as a commitment runs; the student: its action), then
the student's deterministic policy acts until ``horizon`` steps, and the discounted return is
the candidate's measured value. The critic's choice is a *hit* when it is the candidate of
highest measured value.

The replay sets the MuJoCo state (``qpos``, ``qvel``) of an env without a time limit, so it
needs a task built on Gymnasium's ``MujocoEnv``; it is deterministic apart from stochastic
advisors (the random advisor draws new actions during its commitment).
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any, cast

import numpy as np

from advice_gym.algorithms.ibrl import IBRL
from advice_gym.algorithms.td3 import TD3
from advice_gym.guided_env import GuidedEnv

__all__ = ["SelectionCheck", "check_selection", "replayed_return"]


@dataclass(frozen=True)
class SelectionCheck:
    """What `check_selection` measured over its states.

    Attributes:
        names: the candidates: the advisors in library order, then ``"student"``.
        states: how many states were checked.
        hit_rate: the share of states where the critic's choice has the highest measured value.
        chosen: per candidate, the share of states where the critic chose it.
        best: per candidate, the share of states where its measured value is the highest.
        regret: the mean over states of the best measured value minus the chosen one's.
        possible: the mean over states of the best measured value minus the student's
            action's: what a choice that always hits would gain over the student alone.
        gained: the mean over states of the chosen candidate's measured value minus the
            student's action's: what the critic's choices gain (``possible - regret``).
        agreement: per advisor, the share of states where the critic orders it and the
            student's action as their measured values do (0.5 is chance; states where the
            advice is invalid are left out). Unlike the hit rate, it is not lowered by a
            noisy replay of another candidate (the random advisor's).
        critic: per candidate, the mean of the critic's ``Q(s, a)`` over the states.
        measured: per candidate, the mean of its measured value over the states.
    """

    names: tuple[str, ...]
    states: int
    hit_rate: float
    chosen: dict[str, float] = field(default_factory=dict)
    best: dict[str, float] = field(default_factory=dict)
    regret: float = float("nan")
    possible: float = float("nan")
    gained: float = float("nan")
    agreement: dict[str, float] = field(default_factory=dict)
    critic: dict[str, float] = field(default_factory=dict)
    measured: dict[str, float] = field(default_factory=dict)


def replayed_return(
    sim: Any,
    state: tuple[np.ndarray, np.ndarray],
    obs: np.ndarray,
    first_steps: Callable[[np.ndarray, int], np.ndarray],
    policy: Callable[[np.ndarray], np.ndarray],
    *,
    commitment: int,
    horizon: int,
    gamma: float,
) -> float:
    """The discounted return from ``state``: ``first_steps(obs, t)`` acts for the first
    ``commitment`` steps, then ``policy(obs)``, for at most ``horizon`` steps or until the
    task terminates.

    Args:
        sim: an unwrapped ``MujocoEnv`` (no time limit), reset once.
        state: ``(qpos, qvel)`` to start from.
        obs: the observation of that state.
        first_steps: the candidate's action at step ``t`` of its commitment.
        policy: the action after it.
        commitment: steps of the candidate.
        horizon: steps in all.
        gamma: the discount.
    """
    sim.set_state(*state)
    total, discount = 0.0, 1.0
    for t in range(horizon):
        action = first_steps(obs, t) if t < commitment else policy(obs)
        obs, reward, terminated, _, _ = sim.step(action)
        total += discount * float(reward)
        discount *= gamma
        if terminated:
            break
    return total


def check_selection(
    agent: TD3,
    env: GuidedEnv[Any, Any],
    sim: Any,
    *,
    episodes: int,
    seed: int,
    every: int,
    commitment: int,
    horizon: int,
    which: str = "target",
) -> SelectionCheck:
    """Check eq. 5's hard choice at every ``every``-th state of the student's own episodes.

    Args:
        agent: the trained learner (its critic scores, its actor is the student).
        env: a `GuidedEnv` of the task with the run's advisors (it offers the advice).
        sim: the same task's unwrapped ``MujocoEnv`` (no time limit), for the replays.
        episodes: student-alone episodes to draw states from (deterministic actions).
        seed: episode ``i`` is reset with ``seed + i``.
        every: check one state in this many.
        commitment: the steps an advisor acts once chosen (the run's ``advice.commitment``).
        horizon: the steps of each replay.
        which: the critic (and actor, for the student's candidate) that scores the candidates,
            as in `advice_gym.algorithms.lea.select_advice`. An `IBRL` learner scores them
            with its own rule (`IBRL.choice_values`, the online actor's candidate) instead.
    """
    names = (*env.advisor_names, "student")
    critic_rows: list[np.ndarray] = []
    measured_rows: list[np.ndarray] = []
    sim.reset(seed=seed)
    for episode in range(episodes):
        obs, info = env.reset(seed=seed + episode)
        done, t = False, 0
        while not done:
            if t % every == 0:
                critic, measured = _score_state(
                    agent, env, sim, obs, info, commitment=commitment, horizon=horizon, which=which
                )
                critic_rows.append(critic)
                measured_rows.append(measured)
            obs, _, terminated, truncated, info = env.step(agent.act(obs))
            done, t = bool(terminated or truncated), t + 1
    if not critic_rows:
        return SelectionCheck(names, 0, float("nan"))
    critic_values, measured_values = np.stack(critic_rows), np.stack(measured_rows)
    chosen, best = critic_values.argmax(axis=1), measured_values.argmax(axis=1)
    rows = np.arange(len(chosen))

    def shares(index: np.ndarray) -> dict[str, float]:
        return {name: float(np.mean(index == k)) for k, name in enumerate(names)}

    return SelectionCheck(
        names=names,
        states=len(chosen),
        hit_rate=float(np.mean(chosen == best)),
        chosen=shares(chosen),
        best=shares(best),
        regret=float(np.mean(measured_values[rows, best] - measured_values[rows, chosen])),
        possible=float(np.mean(measured_values[rows, best] - measured_values[:, -1])),
        gained=float(np.mean(measured_values[rows, chosen] - measured_values[:, -1])),
        agreement={
            name: _agreement(
                critic_values[:, k],
                measured_values[:, k],
                critic_values[:, -1],
                measured_values[:, -1],
            )
            for k, name in enumerate(names[:-1])
        },
        critic=dict(zip(names, critic_values.mean(axis=0).tolist(), strict=True)),
        measured=dict(zip(names, measured_values.mean(axis=0).tolist(), strict=True)),
    )


def _agreement(
    critic: np.ndarray,
    measured: np.ndarray,
    critic_student: np.ndarray,
    measured_student: np.ndarray,
) -> float:
    """The share of states (with valid advice) where ``critic - critic_student`` has the sign
    of ``measured - measured_student``."""
    valid = np.isfinite(critic)
    if not valid.any():
        return float("nan")
    said = np.sign(critic[valid] - critic_student[valid])
    found = np.sign(measured[valid] - measured_student[valid])
    return float(np.mean(said == found))


def _score_state(
    agent: TD3,
    env: GuidedEnv[Any, Any],
    sim: Any,
    obs: np.ndarray,
    info: dict[str, Any],
    *,
    commitment: int,
    horizon: int,
    which: str,
) -> tuple[np.ndarray, np.ndarray]:
    """The critic's value and the measured value of each candidate at one state; an advisor
    whose advice is invalid there scores ``-inf`` on both."""
    data = env.unwrapped.data  # type: ignore[attr-defined]
    state = (data.qpos.copy(), data.qvel.copy())
    advice = np.asarray(info["advice"], dtype=np.float32)
    valid = np.asarray(info["advice_valid"], dtype=bool)
    ibrl = isinstance(agent, IBRL)  # its own rule: the online actor, its pessimistic target
    student = agent.policy_mean(obs, "online" if ibrl else which)
    candidates = np.concatenate([advice.reshape(len(advice), -1), student.reshape(1, -1)])
    if ibrl:
        critic = cast(IBRL, agent).choice_values(obs, candidates).astype(np.float64)
    else:
        states = np.repeat(np.reshape(obs, (1, -1)).astype(np.float32), len(candidates), axis=0)
        critic = agent.first_critic_values(states, candidates, which).astype(np.float64)
    measured = np.empty(len(candidates))

    def student_policy(o: np.ndarray) -> np.ndarray:
        return agent.act(o)

    for k in range(len(candidates)):
        if k < len(advice) and not valid[k]:
            critic[k] = measured[k] = -np.inf
            continue

        def first_steps(o: np.ndarray, t: int, k: int = k) -> np.ndarray:
            if k == len(advice):  # the student's own action, as eq. 5 scored it, then its own
                return candidates[k] if t == 0 else agent.act(o)
            return advice[k] if t == 0 else env.library(np.asarray(o)[None])[0][0, k]

        measured[k] = replayed_return(
            sim,
            state,
            obs,
            first_steps,
            student_policy,
            commitment=commitment if k < len(advice) else 1,
            horizon=horizon,
            gamma=agent.config.gamma,
        )
    return critic, measured
