"""ONNX advisors: SB3's documented export of a TD3 actor, graph checks, batching."""

from __future__ import annotations

import warnings

import gymnasium as gym
import numpy as np
import pytest

ort = pytest.importorskip("onnxruntime")
torch = pytest.importorskip("torch")
sb3 = pytest.importorskip("stable_baselines3")

from adapters.formats.onnx import OnnxAdvisor  # noqa: E402
from advice_gym import AdvisorFileError, GuidedEnv  # noqa: E402

HOPPER = gym.make("Hopper-v5")
SPACES = {"observation_space": HOPPER.observation_space, "action_space": HOPPER.action_space}


class _OnnxableActor(torch.nn.Module):
    """As in SB3's export guide: forward(obs) returns the deterministic (squashed) action."""

    def __init__(self, actor: torch.nn.Module) -> None:
        super().__init__()
        self.actor = actor

    def forward(self, observation: torch.Tensor) -> torch.Tensor:
        return self.actor(observation)  # a TD3 actor is deterministic


def _export(module, path, obs_size=11, dynamic=True):
    kwargs = {"dynamic_axes": {"input": {0: "batch"}}} if dynamic else {}
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        torch.onnx.export(
            module,
            torch.zeros(1, obs_size),
            str(path),
            opset_version=17,
            input_names=["input"],
            dynamo=False,
            **kwargs,
        )


@pytest.fixture(scope="module")
def td3_export(tmp_path_factory):
    folder = tmp_path_factory.mktemp("onnx")
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        model = sb3.TD3(
            "MlpPolicy",
            gym.make("Hopper-v5"),
            learning_starts=100,
            seed=0,
            policy_kwargs={"net_arch": [32, 32]},
            verbose=0,
        )
        model.learn(250)
    path = folder / "td3_actor.onnx"
    _export(_OnnxableActor(model.policy.actor), path)
    return model, path


def test_sb3_td3_export_matches_predict_with_rescaling(td3_export):
    model, path = td3_export
    advisor = OnnxAdvisor(path, squashed=True, **SPACES)
    assert (advisor.input_name, advisor.name) == ("input", "td3_actor")
    env = GuidedEnv(gym.make("Hopper-v5"), [advisor], random_advisor=False)
    obs, info = env.reset(seed=0)
    for _ in range(50):
        expected, _ = model.predict(obs, deterministic=True)
        np.testing.assert_allclose(info["advice"][0], expected, atol=1e-5)
        obs, _, terminated, truncated, info = env.step(env.action_space.sample())
        if terminated or truncated:
            obs, info = env.reset()
    batch = np.random.default_rng(0).normal(size=(7, 11)).astype(np.float32)
    assert advisor(batch).shape == (7, 3)


def test_graph_with_fixed_batch_of_one_is_run_row_by_row(tmp_path):
    net = torch.nn.Sequential(torch.nn.Linear(11, 8), torch.nn.Tanh(), torch.nn.Linear(8, 3))
    path = tmp_path / "fixed.onnx"
    _export(net, path, dynamic=False)
    advisor = OnnxAdvisor(path, **SPACES)
    obs = np.random.default_rng(1).normal(size=(5, 11)).astype(np.float32)
    with torch.no_grad():
        np.testing.assert_allclose(advisor(obs), net(torch.from_numpy(obs)).numpy(), atol=1e-6)


def test_graph_checks(tmp_path):
    walker = gym.make("Walker2d-v5")
    net = torch.nn.Sequential(torch.nn.Linear(11, 3))
    path = tmp_path / "hopper.onnx"
    _export(net, path)
    with pytest.raises(AdvisorFileError, match=r"hopper\.onnx: input 'input' has shape.*17"):
        OnnxAdvisor(
            path, observation_space=walker.observation_space, action_space=HOPPER.action_space
        )
    with pytest.raises(AdvisorFileError, match=r"output .* has shape.*6"):
        OnnxAdvisor(
            path, observation_space=HOPPER.observation_space, action_space=walker.action_space
        )

    class TwoInputs(torch.nn.Module):
        def forward(self, a, b):
            return a + b

    two = tmp_path / "two.onnx"
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        torch.onnx.export(
            TwoInputs(),
            (torch.zeros(1, 11), torch.zeros(1, 11)),
            str(two),
            input_names=["a", "b"],
            dynamo=False,
        )
    with pytest.raises(AdvisorFileError, match=r"has 2 inputs \['a', 'b'\]"):
        OnnxAdvisor(two, **SPACES)
    junk = tmp_path / "junk.onnx"
    junk.write_bytes(b"not a model")
    with pytest.raises(AdvisorFileError, match=r"junk\.onnx: is not a loadable ONNX model"):
        OnnxAdvisor(junk, **SPACES)
