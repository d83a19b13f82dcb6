"""Reuse probability and commitment as schedules: the values in force at each step, what LEA's
acting rule does with them, and a run whose consultations stop when its schedule says."""

from __future__ import annotations

import csv

import gymnasium as gym
import numpy as np
import pytest

pytest.importorskip("torch")

from conftest import pendulum_config

from advice_gym import CallableAdvisor, GuidedEnv
from advice_gym.algorithms import (
    TD3,
    AdviceConfig,
    AgentConfig,
    ConfigError,
    Trainer,
    lea,
)


def test_the_value_in_force_is_the_last_point_at_or_before_the_step():
    advice = AdviceConfig(
        commitment=5,
        reuse_prob=0.2,
        commitment_schedule=((1000, 3), (5000, 1)),
        reuse_schedule=((0, 1.0), (2000, 0.5)),
    )
    by_step = {s: (advice.at(s).commitment, advice.at(s).reuse_prob) for s in (0, 999, 1000)}
    assert by_step == {0: (5, 1.0), 999: (5, 1.0), 1000: (3, 1.0)}
    assert (advice.at(4999).commitment, advice.at(4999).reuse_prob) == (3, 0.5)
    assert (advice.at(10**6).commitment, advice.at(10**6).reuse_prob) == (1, 0.5)
    assert [advice.next_change(s) for s in (0, 1000, 2000, 5000)] == [1000, 2000, 5000, None]
    assert AdviceConfig().at(123) is not None and AdviceConfig().next_change(0) is None


@pytest.mark.parametrize(
    ("schedule", "message"),
    [
        ({"reuse_schedule": ((100, 0.5), (50, 0.2))}, "increasing"),
        ({"reuse_schedule": ((0, 1.5),)}, "between 0.0 and 1.0"),
        ({"commitment_schedule": ((0, 0),)}, "at least 1"),
        ({"commitment_schedule": ((-5, 2),)}, ">= 0"),
    ],
)
def test_bad_schedules_are_named(schedule, message):
    from advice_gym.algorithms import load_config

    overrides = {f"advice.{key}": [list(p) for p in value] for key, value in schedule.items()}
    with pytest.raises(ConfigError, match=message):
        load_config(overrides=overrides)


def test_lea_acting_commits_for_the_commitment_in_force(monkeypatch):
    """With the choice forced to the advisor, the commitment lasts exactly the scheduled C."""
    env = GuidedEnv(
        gym.make("Pendulum-v1"), [CallableAdvisor(lambda o: np.zeros((len(o), 1)), name="zero")]
    )
    obs, info = env.reset(seed=0)
    agent = TD3(3, env.action_space, AgentConfig(hidden_sizes=(8,)))
    monkeypatch.setattr(lea, "select_advice", lambda *args, **kwargs: 0)
    advice = AdviceConfig(reuse_prob=1.0, commitment_schedule=((0, 2), (100, 7)))
    rng = np.random.default_rng(0)
    for step, length in ((0, 2), (150, 7)):
        env.cancel_commitment()
        lea.lea_act(agent, obs, info, env, rng, advice.at(step))
        assert env.commitment_left == length
        followed = 0
        while env.committed_advisor is not None:
            obs, _, _, _, info = env.step(np.zeros(1, np.float32))
            followed += int(info["acted_by"]) == 0
        assert followed == length


def test_a_run_stops_consulting_when_its_reuse_schedule_reaches_zero(tmp_path):
    config = pendulum_config(
        tmp_path,
        "lea-v",
        steps=900,
        **{
            "eval_every": 300,
            "eval_episodes": 1,
            "agent.warmup_steps": 100,
            "agent.hidden_sizes": [16],
            "advice.commitment": 1,
            "advice.reuse_schedule": [[0, 1.0], [600, 0.0]],
        },
    )
    result = Trainer(config).run()
    rows = list(csv.DictReader(result.metrics_csv.open()))
    assert [float(r["reuse_prob"]) for r in rows] == [1.0, 0.0, 0.0]
    assert [int(r["commitment"]) for r in rows] == [1, 1, 1]
    consulted = [float(r["acted_random"]) for r in rows]
    assert consulted[0] > 0.0 and consulted[1] > 0.0  # steps 300-600 still consult
    assert consulted[2] == 0.0  # from step 600 on, the student alone acts
