"""Stable-Baselines3 advisors: real models trained here, secure loading, bad files."""

from __future__ import annotations

import base64
import io
import json
import os
import pickle
import warnings
import zipfile

import gymnasium as gym
import numpy as np
import pytest

sb3 = pytest.importorskip("stable_baselines3")
torch = pytest.importorskip("torch")

from stable_baselines3.common.vec_env import DummyVecEnv, VecNormalize  # noqa: E402

from adapters.formats.sb3 import load_sb3_advisor, load_vecnormalize_stats  # noqa: E402
from advice_gym import AdvisorFileError, GuidedEnv  # noqa: E402

ALGOS = {
    "TD3": {"learning_starts": 100},
    "DDPG": {"learning_starts": 100},
    "SAC": {"learning_starts": 100},
    "PPO": {"n_steps": 128, "batch_size": 64, "n_epochs": 2},
    "A2C": {"n_steps": 16},
}


@pytest.fixture(scope="module")
def trained(tmp_path_factory):
    """Each algorithm trained a few hundred steps on Hopper-v5 with VecNormalize, and saved."""
    folder = tmp_path_factory.mktemp("sb3")
    out = {}
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        for algo, kwargs in ALGOS.items():
            venv = VecNormalize(DummyVecEnv([lambda: gym.make("Hopper-v5")]), norm_reward=False)
            policy_kwargs = {"net_arch": [32, 32]}
            if algo == "PPO":
                policy_kwargs["activation_fn"] = torch.nn.ReLU
            model = getattr(sb3, algo)(
                "MlpPolicy", venv, seed=0, verbose=0, policy_kwargs=policy_kwargs, **kwargs
            )
            model.learn(300)
            model.save(folder / f"{algo}.zip")
            venv.save(folder / f"{algo}-vecnormalize.pkl")
            out[algo] = (model, venv, folder / f"{algo}.zip", folder / f"{algo}-vecnormalize.pkl")
    return out


@pytest.mark.parametrize("algo", list(ALGOS))
def test_advice_equals_model_predict(trained, algo):
    model, venv, path, stats = trained[algo]
    hopper = gym.make("Hopper-v5")
    advisor = load_sb3_advisor(
        path,
        observation_space=hopper.observation_space,
        action_space=hopper.action_space,
        vecnormalize=stats,
    )
    assert advisor.name == algo
    env = GuidedEnv(hopper, [advisor], random_advisor=False)
    obs, info = env.reset(seed=0)
    worst = 0.0
    for _ in range(200):
        expected, _ = model.predict(venv.normalize_obs(obs), deterministic=True)
        worst = max(worst, float(np.abs(info["advice"][0] - expected).max()))
        obs, _, terminated, truncated, info = env.step(env.action_space.sample())
        if terminated or truncated:
            obs, info = env.reset()
    assert worst < 1e-5


def test_without_vecnormalize_matches_raw_predict(trained):
    model, _, path, _ = trained["TD3"]
    hopper = gym.make("Hopper-v5")
    advisor = load_sb3_advisor(
        path, observation_space=hopper.observation_space, action_space=hopper.action_space
    )
    env = GuidedEnv(hopper, [advisor], random_advisor=False)
    obs, info = env.reset(seed=1)
    expected, _ = model.predict(obs, deterministic=True)
    np.testing.assert_allclose(info["advice"][0], expected, atol=1e-5)


class _Exploit:
    def __init__(self, marker: str) -> None:
        self.marker = marker

    def __reduce__(self):
        return (os.system, (f"touch {self.marker}",))


def _rewrite(src, dst, replace):
    with zipfile.ZipFile(src) as zin, zipfile.ZipFile(dst, "w") as zout:
        for item in zin.namelist():
            data = zin.read(item)
            zout.writestr(item, replace.get(item, data))


def test_malicious_zip_executes_nothing(trained, tmp_path):
    _, _, path, _ = trained["TD3"]
    hopper = gym.make("Hopper-v5")
    marker = tmp_path / "pwned"
    payload = base64.b64encode(pickle.dumps(_Exploit(str(marker)))).decode()
    with zipfile.ZipFile(path) as archive:
        data = json.loads(archive.read("data"))
    for key in ("policy_class", "observation_space", "lr_schedule"):
        entry = data.get(key) if isinstance(data.get(key), dict) else {}
        data[key] = {**entry, ":serialized:": payload}
    evil_data = tmp_path / "evil_data.zip"
    _rewrite(path, evil_data, {"data": json.dumps(data).encode()})
    advisor = load_sb3_advisor(
        evil_data, observation_space=hopper.observation_space, action_space=hopper.action_space
    )
    assert advisor(np.zeros((1, 11))).shape == (1, 3)
    assert not marker.exists()

    buffer = io.BytesIO()
    torch.save({"actor.mu.0.weight": _Exploit(str(marker))}, buffer)
    evil_weights = tmp_path / "evil_weights.zip"
    _rewrite(path, evil_weights, {"policy.pth": buffer.getvalue()})
    with pytest.raises(AdvisorFileError, match=r"evil_weights.zip: policy.pth holds objects"):
        load_sb3_advisor(
            evil_weights,
            observation_space=hopper.observation_space,
            action_space=hopper.action_space,
        )
    assert not marker.exists()

    evil_stats = tmp_path / "evil.pkl"
    evil_stats.write_bytes(pickle.dumps(_Exploit(str(marker))))
    with pytest.raises(AdvisorFileError, match=r"evil\.pkl.*forbidden global"):
        load_vecnormalize_stats(evil_stats)
    assert not marker.exists()


def test_vecnormalize_stats_are_read_without_unpickling_code(trained):
    _, venv, _, stats = trained["SAC"]
    read = load_vecnormalize_stats(stats)
    np.testing.assert_allclose(read["mean"], venv.obs_rms.mean)
    np.testing.assert_allclose(read["var"], venv.obs_rms.var)
    assert read["clip_obs"] == venv.clip_obs and read["epsilon"] == venv.epsilon


def test_bad_files_get_clear_errors(trained, tmp_path):
    _, _, path, _ = trained["TD3"]
    hopper, walker = gym.make("Hopper-v5"), gym.make("Walker2d-v5")
    spaces_ = {"observation_space": hopper.observation_space, "action_space": hopper.action_space}
    not_zip = tmp_path / "model.zip"
    not_zip.write_text("hello")
    with pytest.raises(AdvisorFileError, match=r"model\.zip: is not a Stable-Baselines3 zip"):
        load_sb3_advisor(not_zip, **spaces_)
    truncated = tmp_path / "truncated.zip"
    truncated.write_bytes(path.read_bytes()[:2000])
    with pytest.raises(AdvisorFileError, match=r"truncated.zip"):
        load_sb3_advisor(truncated, **spaces_)
    with pytest.raises(AdvisorFileError, match=r"observation shape is \(11,\).*\(17,\)"):
        load_sb3_advisor(
            path, observation_space=walker.observation_space, action_space=hopper.action_space
        )
    with pytest.raises(AdvisorFileError, match=r"action shape is \(3,\).*\(6,\)"):
        load_sb3_advisor(
            path, observation_space=hopper.observation_space, action_space=walker.action_space
        )
    buffer = io.BytesIO()
    torch.save({"q_net.q_net.0.weight": torch.zeros(4, 11)}, buffer)
    unsupported = tmp_path / "dqn.zip"
    _rewrite(path, unsupported, {"policy.pth": buffer.getvalue()})
    with pytest.raises(AdvisorFileError, match="unsupported policy"):
        load_sb3_advisor(unsupported, **spaces_)
    no_policy = tmp_path / "empty.zip"
    with zipfile.ZipFile(no_policy, "w") as archive:
        archive.writestr("data", "{}")
    with pytest.raises(AdvisorFileError, match=r"no \['policy.pth'\]"):
        load_sb3_advisor(no_policy, **spaces_)


def _pendulum(low: float, high: float) -> gym.Env:
    env = gym.make("Pendulum-v1")  # torques in [-2, 2]
    if (low, high) == (-2.0, 2.0):
        return env
    return gym.wrappers.RescaleAction(env, np.float32(low), np.float32(high))


@pytest.mark.parametrize(
    ("source", "target"),
    [((-2.0, 2.0), (-4.0, 4.0)), ((-1.0, 1.0), (-2.0, 2.0)), ((-2.0, 2.0), (-1.0, 1.0))],
    ids=["wider-target", "wider-source-units", "narrower-target"],
)
def test_advice_is_predict_in_the_sources_units_clipped_to_the_target(tmp_path, source, target):
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        model = sb3.TD3(
            "MlpPolicy",
            _pendulum(*source),
            learning_starts=50,
            seed=0,
            verbose=0,
            policy_kwargs={"net_arch": [16]},
        )
        model.learn(120)
    model.save(tmp_path / "td3.zip")
    target_env = _pendulum(*target)
    advisor = load_sb3_advisor(
        tmp_path / "td3.zip",
        observation_space=target_env.observation_space,
        action_space=target_env.action_space,
    )
    assert advisor.source_action_space.high.tolist() == [source[1]]
    env = GuidedEnv(target_env, [advisor], random_advisor=False)
    obs, info = env.reset(seed=0)
    for _ in range(30):
        expected = np.clip(model.predict(obs, deterministic=True)[0], *target)
        np.testing.assert_allclose(info["advice"][0], expected, rtol=1e-5, atol=1e-6)
        obs, _, _, _, info = env.step(env.action_space.sample())
