"""The Advisor protocol and the callable / torch helpers."""

from __future__ import annotations

import gymnasium as gym
import numpy as np
import pytest
from conftest import make_mlp

from advice_gym import Advisor, CallableAdvisor, GuidedEnv, TorchModuleAdvisor, as_advisor


def test_protocol_accepts_any_object_with_name_and_call():
    class Mine:
        name = "mine"

        def __call__(self, observations):
            return np.zeros((len(observations), 3))

    assert isinstance(Mine(), Advisor)
    assert as_advisor(Mine()).name == "mine"
    assert not isinstance(object(), Advisor)


def test_as_advisor_wraps_functions_and_needs_names():
    def lean(obs):
        return np.ones((len(obs), 3))

    assert as_advisor(lean).name == "lean"
    with pytest.raises(ValueError, match="name="):
        as_advisor(lambda obs: obs)
    with pytest.raises(TypeError):
        as_advisor(3)


def test_torch_module_advisor_matches_the_module_and_runs_in_guided_env():
    torch = pytest.importorskip("torch")
    torch.manual_seed(0)
    net = torch.nn.Sequential(torch.nn.Linear(11, 16), torch.nn.Tanh(), torch.nn.Linear(16, 3))
    advisor = as_advisor(net, name="torch-net")
    assert isinstance(advisor, TorchModuleAdvisor)
    obs = np.random.default_rng(0).normal(size=(4, 11))
    with torch.no_grad():
        expected = net(torch.as_tensor(obs, dtype=torch.float32)).numpy()
    np.testing.assert_allclose(advisor(obs), expected, rtol=1e-6)
    env = GuidedEnv(gym.make("Hopper-v5"), [advisor, make_mlp("mlp")])
    obs, info = env.reset(seed=0)
    with torch.no_grad():
        row = net(torch.as_tensor(obs[None], dtype=torch.float32)).numpy()[0]
    np.testing.assert_allclose(info["advice"][0], np.clip(row, -1, 1), rtol=1e-6)


def test_callable_advisor_applies_its_transform_and_validates():
    advisor = CallableAdvisor(lambda o: o[:, :3], name="c", observation_transform=lambda o: o * 2)
    np.testing.assert_array_equal(advisor(np.ones((1, 5))), [[2, 2, 2]])
    with pytest.raises(TypeError, match="callable"):
        CallableAdvisor(3, name="x")  # type: ignore[arg-type]
    with pytest.raises(TypeError, match="Box"):
        CallableAdvisor(np.tanh, name="x", action_space=gym.spaces.Discrete(2))  # type: ignore[arg-type]
