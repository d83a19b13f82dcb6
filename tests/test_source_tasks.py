"""Source tasks: registered, same spaces as their target, really different, robust to copies."""

from __future__ import annotations

import copy
import pickle
import warnings

import gymnasium as gym
import numpy as np
import pytest
from gymnasium.utils.env_checker import check_env

import adapters.source_tasks as source_tasks
from adapters.cli import main as cli_main
from adapters.source_tasks import SOURCE_TASKS, make_modified_env, scaled_model_xml

pytest.importorskip("shimmy")
import shimmy

gym.register_envs(shimmy)
gym.register_envs(source_tasks)

REWARD_KEYS = {
    "forward_reward_weight",
    "ctrl_cost_weight",
    "reward",
    "walker_speed",
    "walker_direction",
}
TASKS = {task.id: task for task in SOURCE_TASKS}


def _make(env_id: str) -> gym.Env:
    env = gym.make(env_id)
    if env_id.startswith("dm_control/"):
        env = gym.wrappers.FlattenObservation(env)
    return env


def _rollout(env: gym.Env, steps: int = 60, seed: int = 3):
    actions = np.random.default_rng(seed).uniform(-1, 1, (steps, *env.action_space.shape))
    obs, _ = env.reset(seed=seed)
    observations, rewards, infos = [obs], [], []
    for action in actions:
        obs, reward, terminated, truncated, info = env.step(action.astype(np.float32))
        observations.append(obs)
        rewards.append(float(reward))
        infos.append(info)
        if terminated or truncated:
            break
    return np.array(observations), np.array(rewards), infos


def test_the_henderson_suite_is_complete():
    ids = {t.name for t in SOURCE_TASKS if t.suite == "henderson2017"}
    assert len(ids) == 3 * 4 + 2 * 2 * 4 + 2 * 5
    assert {
        "HopperGravityHalf",
        "Walker2dBigFoot",
        "HalfCheetahSmallHead",
        "Walker2dGravityOneAndQuarter",
    } <= ids


@pytest.mark.parametrize("env_id", sorted(TASKS))
def test_same_spaces_as_target_and_really_different(env_id):
    task = TASKS[env_id]
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        source, target = _make(env_id), _make(task.target)
        assert source.observation_space == target.observation_space
        assert source.action_space == target.action_space
        source_obs, source_rewards, infos = _rollout(source)
        target_obs, target_rewards, _ = _rollout(target)
    n = min(len(source_rewards), len(target_rewards))
    if REWARD_KEYS & set(task.kwargs):
        np.testing.assert_allclose(source_obs[: n + 1], target_obs[: n + 1])  # same dynamics
        assert not np.allclose(source_rewards[:n], target_rewards[:n])
        if "reward" in task.kwargs:  # a reward wrapper keeps the target's reward
            original = np.array([info["original_reward"] for info in infos[:n]])
            np.testing.assert_allclose(original, target_rewards[:n])
    else:
        assert not np.allclose(source_obs[1 : n + 1], target_obs[1 : n + 1])


@pytest.mark.parametrize("env_id", sorted(TASKS))
def test_check_env_passes(env_id):
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        check_env(gym.make(env_id), skip_render_check=True)


def test_runtime_edits_survive_pickling_and_deepcopy():
    env = gym.make("advice_gym/HopperHeavyTorso-v0")
    torso_mass = env.unwrapped.model.body_mass[1]
    assert torso_mass == pytest.approx(2 * gym.make("Hopper-v5").unwrapped.model.body_mass[1])
    for clone in (copy.deepcopy(env), pickle.loads(pickle.dumps(env))):
        assert clone.unwrapped.model.body_mass[1] == pytest.approx(torso_mass)
        assert clone.unwrapped.model.body_subtreemass[0] == pytest.approx(
            env.unwrapped.model.body_subtreemass[0]
        )
    half = copy.deepcopy(gym.make("advice_gym/Walker2dGravityHalf-v0"))
    assert half.unwrapped.model.opt.gravity[2] == pytest.approx(-9.81 / 2)


def test_mass_edits_update_derived_quantities():
    env = make_modified_env("Hopper-v5", body_mass={"torso": 3.0})
    base = gym.make("Hopper-v5").unwrapped.model
    model = env.unwrapped.model
    assert model.body_subtreemass[0] == pytest.approx(
        base.body_subtreemass[0] + 2 * base.body_mass[1]
    )


@pytest.mark.parametrize("mode", ["sync", "async"])
def test_vector_envs_get_the_edits(mode):
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        envs = gym.make_vec("advice_gym/HopperBigTorso-v0", num_envs=2, vectorization_mode=mode)
        single = gym.make("advice_gym/HopperBigTorso-v0")
        target = gym.make("Hopper-v5")
    actions = np.random.default_rng(0).uniform(-1, 1, (20, 3)).astype(np.float32)
    obs, _ = envs.reset(seed=[5, 5])
    single_obs, _ = single.reset(seed=5)
    target.reset(seed=5)
    for action in actions:
        obs, *_ = envs.step(np.stack([action, action]))
        single_obs, *_ = single.step(action)
        target_obs, *_ = target.step(action)
    envs.close()
    np.testing.assert_allclose(obs[0], single_obs)
    np.testing.assert_allclose(obs[1], single_obs)
    assert not np.allclose(single_obs, target_obs)


def test_geometry_edits_change_volumes_and_keep_the_rest():
    big = gym.make("advice_gym/HalfCheetahBigTorso-v0").unwrapped.model
    base = gym.make("HalfCheetah-v5").unwrapped.model
    assert big.body_mass[1] > 1.5 * base.body_mass[1]
    np.testing.assert_allclose(big.body_mass[2:], base.body_mass[2:], rtol=1e-6)
    foot = gym.make("advice_gym/Walker2dBigFoot-v0").unwrapped.model
    walker = gym.make("Walker2d-v5").unwrapped.model
    foot_ids = [foot.geom("foot_geom").id, foot.geom("foot_left_geom").id]
    np.testing.assert_allclose(foot.geom_size[foot_ids, 0], 1.25 * walker.geom_size[foot_ids, 0])
    np.testing.assert_allclose(foot.geom_size[foot_ids, 1], walker.geom_size[foot_ids, 1])


@pytest.mark.parametrize(
    ("call", "message"),
    [
        (lambda: scaled_model_xml("Hopper", {"head": 1.2}), r"no body part\(s\) \['head'\]"),
        (lambda: scaled_model_xml("Ant", {"torso": 1.2}), "no geometry edits for 'Ant'"),
        (lambda: scaled_model_xml("Hopper", {"torso": -1.0}), "must be > 0"),
        (lambda: make_modified_env("Hopper-v5", body_mass={"tail": 2.0}), "no body named 'tail'"),
        (lambda: make_modified_env("Hopper-v5", friction=-1.0), "friction must be"),
        (
            lambda: make_modified_env("Hopper-v5", reward={"kind": "dance"}),
            "unknown reward modifier",
        ),
        (
            lambda: make_modified_env("Hopper-v5", reward={"kind": "jump", "height": 1}),
            "reward modifier 'jump'",
        ),
    ],
)
def test_bad_modifications_are_rejected(call, message):
    with pytest.raises(ValueError, match=message):
        call()


def test_dm_control_bad_modifications_are_rejected():
    from adapters.source_tasks.dm_control_edits import make_dm_control_source

    with pytest.raises(ValueError, match="no geom named 'wing'"):
        make_dm_control_source("walker", "run", geom_scale={"wing": 1.2})
    with pytest.raises(ValueError, match="walker domain only"):
        make_dm_control_source("finger", "turn_hard", walker_speed=2.0)
    with pytest.raises(ValueError, match="disables gravity"):
        make_dm_control_source("finger", "turn_hard", gravity=0.5)
    with pytest.raises(ValueError, match="unsupported dm_control domain"):
        make_dm_control_source("humanoid", "run")


def test_tasks_command_lists_tasks_and_changes(capsys):
    assert cli_main(["tasks", "--target", "Walker2d", "--suite", "henderson2017"]) == 0
    out = capsys.readouterr().out
    assert "advice_gym/Walker2dBigFoot-v0" in out and "body_scale(foot=1.25)" in out
    assert "Hopper" not in out.split("\n", 1)[1] and "12 source tasks" in out
