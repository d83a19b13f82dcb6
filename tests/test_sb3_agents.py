"""Stable-Baselines3 agents on a GuidedEnv: executed actions in the buffer, LEA's selection."""

from __future__ import annotations

import warnings

import gymnasium as gym
import numpy as np
import pytest

sb3 = pytest.importorskip("stable_baselines3")

from stable_baselines3.common.callbacks import BaseCallback  # noqa: E402
from stable_baselines3.common.vec_env import DummyVecEnv  # noqa: E402

from adapters.agents.sb3 import ExecutedActionReplayBuffer, LEASelection  # noqa: E402
from advice_gym import CallableAdvisor, GuidedEnv, request_commitments  # noqa: E402


class _CommitEvery(BaseCallback):
    """Commits every sub-env to advisor 0 every 7 steps, and records the step infos."""

    def __init__(self) -> None:
        super().__init__()
        self.infos: list[list[dict]] = []

    def _on_step(self) -> bool:
        self.infos.append([dict(i) for i in self.locals["infos"]])
        if self.num_timesteps % 7 == 0:
            request_commitments(self.training_env, [0] * self.training_env.num_envs)
        return True


@pytest.mark.parametrize("algo", ["TD3", "SAC", "DDPG"])
@pytest.mark.parametrize("num_envs", [1, 2])
def test_the_buffer_holds_the_executed_actions(algo, num_envs):
    constant = CallableAdvisor(lambda obs: np.full((len(obs), 1), 1.5), name="push")

    def make():
        return GuidedEnv(gym.make("Pendulum-v1"), [constant], commitment=3)

    venv = DummyVecEnv([make for _ in range(num_envs)])
    model = getattr(sb3, algo)(
        "MlpPolicy",
        venv,
        learning_starts=50,
        seed=0,
        policy_kwargs={"net_arch": [16]},
        replay_buffer_class=ExecutedActionReplayBuffer,
    )
    callback = _CommitEvery()
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        model.learn(150 * num_envs, callback=callback)
    stored = model.replay_buffer.actions[: len(callback.infos)]  # (T, N, 1), scaled to [-1, 1]
    advisor_steps = 0
    for t, infos in enumerate(callback.infos):
        for i, info in enumerate(infos):
            np.testing.assert_allclose(stored[t, i], info["executed_action"] / 2.0, atol=1e-6)
            advisor_steps += int(info["acted_by"] == 0)
    assert advisor_steps > 20  # and those hold 1.5 (0.75 scaled), not the policy's action


class _KnownCritic:
    """Stands in for a trained critic: ``Q(s, a) = -|a - 1.5|`` (the best action is 1.5)."""

    def q1_forward(self, obs, actions):

        return -(actions * 2.0 - 1.5).abs()  # actions arrive scaled to [-1, 1]; Pendulum's +-2


def test_lea_selection_commits_to_the_advisor_the_critic_prefers():
    good = CallableAdvisor(lambda obs: np.full((len(obs), 1), 1.2), name="good")
    bad = CallableAdvisor(lambda obs: np.full((len(obs), 1), -1.5), name="bad")
    venv = LEASelection(
        DummyVecEnv(
            [
                lambda: GuidedEnv(
                    gym.make("Pendulum-v1"), [good, bad], commitment=2, random_advisor=False
                )
            ]
            * 2
        ),
        reuse_prob=1.0,
        seed=0,
    )
    model = sb3.TD3("MlpPolicy", venv, learning_starts=0, policy_kwargs={"net_arch": [8]})
    venv.attach(model)
    model.critic = _KnownCritic()
    venv.reset()
    # the agent's own actions: far from 1.5 in env 0 (an advisor wins), 1.5 in env 1 (it wins)
    _, _, _, infos = venv.step(np.array([[-2.0], [1.5]]))
    assert [int(i["acted_by"]) for i in infos] == [0, -1]
    np.testing.assert_allclose(infos[0]["executed_action"], 1.2)
    # committed for C = 2 steps: the next step executes the advisor without consulting
    _, _, _, infos = venv.step(np.array([[-2.0], [1.5]]))
    assert int(infos[0]["acted_by"]) == 0 and int(infos[0]["commitment_left"]) == 0
    assert venv.commits == 1


def test_lea_selection_waits_for_the_warm_up_and_needs_a_critic():
    good = CallableAdvisor(lambda obs: np.full((len(obs), 1), 1.2), name="good")
    venv = LEASelection(
        DummyVecEnv([lambda: GuidedEnv(gym.make("Pendulum-v1"), [good])]), reuse_prob=1.0
    )
    with pytest.raises(TypeError, match="needs an SB3 off-policy model"):
        venv.attach(object())
    with pytest.raises(ValueError, match="reuse_prob"):
        LEASelection(venv.venv, reuse_prob=2.0)
    model = sb3.TD3("MlpPolicy", venv, learning_starts=100, policy_kwargs={"net_arch": [8]})
    venv.attach(model)
    model.critic = _KnownCritic()
    venv.reset()
    _, _, _, infos = venv.step(np.array([[-2.0]]))
    assert int(infos[0]["acted_by"]) == -1 and venv.commits == 0  # SB3 still acts at random
