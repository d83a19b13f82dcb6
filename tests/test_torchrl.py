"""TorchRL advisors: real TorchRL actors built here, matched against their deterministic output."""

from __future__ import annotations

import gymnasium as gym
import numpy as np
import pytest

torch = pytest.importorskip("torch")
torchrl_modules = pytest.importorskip("torchrl.modules")
tensordict = pytest.importorskip("tensordict")

from tensordict.nn import TensorDictModule  # noqa: E402
from torchrl.envs.utils import ExplorationType, set_exploration_type  # noqa: E402

from adapters.formats.torchrl import load_torchrl_advisor  # noqa: E402
from advice_gym import AdvisorFileError, GuidedEnv  # noqa: E402

HOPPER = gym.make("Hopper-v5")
SPACES = {"observation_space": HOPPER.observation_space, "action_space": HOPPER.action_space}


def _deterministic(actor, obs):
    with torch.no_grad(), set_exploration_type(ExplorationType.DETERMINISTIC):
        batch = tensordict.TensorDict(
            {"observation": torch.as_tensor(obs, dtype=torch.float32)}, batch_size=[len(obs)]
        )
        return actor(batch)["action"].numpy()


def _tanh_normal_actor(low, high):
    torch.manual_seed(0)
    net = torchrl_modules.MLP(in_features=11, out_features=6, num_cells=[32, 32])
    module = TensorDictModule(
        torch.nn.Sequential(net, torchrl_modules.NormalParamExtractor()),
        in_keys=["observation"],
        out_keys=["loc", "scale"],
    )
    return torchrl_modules.ProbabilisticActor(
        module,
        in_keys=["loc", "scale"],
        distribution_class=torchrl_modules.TanhNormal,
        distribution_kwargs={"low": torch.as_tensor(low), "high": torch.as_tensor(high)},
    )


@pytest.mark.parametrize("bounds", [(-1.0, 1.0), (-0.5, 0.8)])
def test_tanh_normal_actor_from_a_state_dict_file(tmp_path, bounds):
    low, high = np.full(3, bounds[0], np.float32), np.full(3, bounds[1], np.float32)
    actor = _tanh_normal_actor(low, high)
    path = tmp_path / "actor.pt"
    torch.save(actor.state_dict(), path)
    advisor = load_torchrl_advisor(path, kind="tanh_normal", low=low, high=high, **SPACES)
    env = GuidedEnv(gym.make("Hopper-v5"), [advisor], random_advisor=False)
    obs, info = env.reset(seed=0)
    for _ in range(50):
        np.testing.assert_allclose(
            info["advice"][0], _deterministic(actor, obs[None])[0], atol=1e-5
        )
        obs, _, terminated, truncated, info = env.step(env.action_space.sample())
        if terminated or truncated:
            obs, info = env.reset()


def test_plain_mlp_actor_from_the_module():
    torch.manual_seed(1)
    actor = torchrl_modules.Actor(
        torchrl_modules.MLP(
            in_features=11, out_features=3, num_cells=[16, 16], activation_class=torch.nn.ReLU
        ),
        in_keys=["observation"],
    )
    advisor = load_torchrl_advisor(actor, kind="mlp", activation="relu", name="plain", **SPACES)
    obs = np.random.default_rng(0).normal(size=(8, 11))
    np.testing.assert_allclose(advisor(obs), _deterministic(actor, obs), atol=1e-5)


def test_bad_state_dicts(tmp_path):
    with pytest.raises(AdvisorFileError, match="6 outputs for 3 actions, this one gives 3"):
        load_torchrl_advisor(
            torchrl_modules.MLP(in_features=11, out_features=3, num_cells=[8]),
            kind="tanh_normal",
            **SPACES,
        )
    with pytest.raises(AdvisorFileError, match="takes 5 inputs"):
        load_torchrl_advisor(
            torchrl_modules.MLP(in_features=5, out_features=3, num_cells=[8]), kind="mlp", **SPACES
        )
    not_chained = {
        "0.weight": torch.zeros(8, 11),
        "0.bias": torch.zeros(8),
        "2.weight": torch.zeros(3, 9),
        "2.bias": torch.zeros(3),
    }
    with pytest.raises(AdvisorFileError, match="do not chain"):
        load_torchrl_advisor(not_chained, kind="mlp", **SPACES)
    garbage = tmp_path / "garbage.pt"
    garbage.write_bytes(b"\x00" * 64)
    with pytest.raises(AdvisorFileError, match=r"garbage\.pt: is not a weights-only"):
        load_torchrl_advisor(garbage, **SPACES)
