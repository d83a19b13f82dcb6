"""The native actor format: round trip, interoperability, and bad files."""

from __future__ import annotations

import json
import struct

import gymnasium as gym
import numpy as np
import pytest
from conftest import make_mlp
from gymnasium import spaces

from advice_gym import AdvisorFileError, GuidedEnv, Normalize, load_actor, save_actor
from advice_gym.advisors.native import read_actor_metadata, read_safetensors, write_safetensors

HOPPER = gym.make("Hopper-v5")
OBS, ACT = HOPPER.observation_space, HOPPER.action_space


def _saved(tmp_path, **kwargs):
    advisor = make_mlp(
        "walker",
        observation_transform=Normalize(np.arange(11.0), np.full(11, 2.0), clip=5.0),
        action_space=spaces.Box(-1.0, 1.0, (3,)),
        **kwargs,
    )
    path = save_actor(
        tmp_path / "actor.safetensors",
        advisor,
        observation_space=OBS,
        action_space=ACT,
        source_task="advice_gym/HopperGravityHalf-v0",
        training_steps=1234,
        measured_return=987.5,
    )
    return advisor, path


def test_round_trip_keeps_actions_and_metadata(tmp_path):
    advisor, path = _saved(tmp_path)
    loaded = load_actor(path, observation_space=OBS, action_space=ACT)
    obs = np.random.default_rng(0).normal(scale=5, size=(32, 11))
    np.testing.assert_allclose(loaded(obs), advisor(obs), rtol=1e-6, atol=1e-6)
    assert loaded.name == "walker" and loaded.action_space == spaces.Box(-1.0, 1.0, (3,))
    meta = read_actor_metadata(path)
    assert meta["source_task"] == "advice_gym/HopperGravityHalf-v0"
    assert meta["training_steps"] == 1234 and meta["measured_return"] == 987.5
    assert meta["architecture"]["sizes"] == [11, 32, 32, 3]
    assert meta["observation_space"]["low"][0] == "-inf"
    env = GuidedEnv(gym.make("Hopper-v5"), [load_actor(path, name="from-file")])
    _, info = env.reset(seed=0)
    assert info["advice"].shape == (2, 3)


def test_files_are_standard_safetensors(tmp_path):
    safetensors_numpy = pytest.importorskip("safetensors.numpy")
    advisor, path = _saved(tmp_path)
    tensors = safetensors_numpy.load_file(str(path))
    np.testing.assert_array_equal(tensors["layers.0.weight"], advisor.weights[0].T)
    safetensors_numpy.save_file(
        {"x": np.ones((2, 3), np.float32)}, str(tmp_path / "x.st"), metadata={"k": "v"}
    )
    ours, metadata = read_safetensors(tmp_path / "x.st")
    np.testing.assert_array_equal(ours["x"], np.ones((2, 3)))
    assert metadata == {"k": "v"}


def test_write_is_atomic_and_leaves_no_temporary_file(tmp_path):
    _saved(tmp_path)
    assert [p.name for p in tmp_path.iterdir()] == ["actor.safetensors"]


def test_truncated_file(tmp_path):
    _, path = _saved(tmp_path)
    raw = path.read_bytes()
    path.write_bytes(raw[: len(raw) - 100])
    with pytest.raises(AdvisorFileError, match=r"actor\.safetensors: is truncated"):
        load_actor(path)
    path.write_bytes(raw[:20])
    with pytest.raises(AdvisorFileError, match="truncated"):
        load_actor(path)


def test_not_a_safetensors_file(tmp_path):
    path = tmp_path / "policy.zip"
    path.write_bytes(b"PK\x03\x04 definitely not safetensors")
    with pytest.raises(AdvisorFileError, match=r"policy\.zip: is not a safetensors file"):
        load_actor(path)
    with pytest.raises(AdvisorFileError, match=r"does-not-exist.*cannot be read"):
        load_actor(tmp_path / "does-not-exist.safetensors")


def test_safetensors_without_our_metadata(tmp_path):
    path = tmp_path / "other.safetensors"
    write_safetensors(path, {"w": np.ones(2, np.float32)}, {"format": "pt"})
    with pytest.raises(AdvisorFileError, match="not an advice-gym actor"):
        load_actor(path)


def test_corrupted_tensor_entry(tmp_path):
    _, path = _saved(tmp_path)
    raw = path.read_bytes()
    (size,) = struct.unpack("<Q", raw[:8])
    header = json.loads(raw[8 : 8 + size])
    header["layers.0.weight"]["shape"] = [7, 7]
    encoded = json.dumps(header).encode()
    encoded += b" " * (-len(encoded) % 8)
    path.write_bytes(struct.pack("<Q", len(encoded)) + encoded + raw[8 + size :])
    with pytest.raises(AdvisorFileError, match=r"corrupted: tensor 'layers.0.weight'"):
        load_actor(path)


def test_shapes_that_do_not_fit_the_env(tmp_path):
    _, path = _saved(tmp_path)
    walker = gym.make("Walker2d-v5")
    with pytest.raises(AdvisorFileError, match=r"observation shape is \(11,\).*\(17,\)"):
        load_actor(path, observation_space=walker.observation_space)
    with pytest.raises(AdvisorFileError, match=r"action shape is \(3,\).*\(6,\)"):
        load_actor(path, action_space=walker.action_space)


def test_only_normalize_transforms_can_be_saved(tmp_path):
    advisor = make_mlp("x", observation_transform=lambda o: o)
    with pytest.raises(ValueError, match="only Normalize"):
        save_actor(tmp_path / "x.safetensors", advisor, observation_space=OBS, action_space=ACT)
