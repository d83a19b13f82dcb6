"""GuidedVectorEnv: the per-env path's behaviour, with one batched evaluation per step."""

from __future__ import annotations

import gymnasium as gym
import numpy as np
import pytest
from conftest import HOPPER_ACT, constant, make_mlp

from advice_gym import NO_ACTION, GuidedEnv, GuidedVectorEnv, request_commitments

MODES = [gym.vector.AutoresetMode.NEXT_STEP, gym.vector.AutoresetMode.SAME_STEP]


def _hopper():
    return gym.wrappers.TimeLimit(gym.make("Hopper-v5"), max_episode_steps=11)


def _library():
    return [make_mlp("mlp"), constant("a", 0.3)]


@pytest.mark.parametrize("mode", MODES)
def test_same_transitions_and_infos_as_a_vector_of_guided_envs(mode):
    n = 3
    batched = GuidedVectorEnv(
        gym.vector.SyncVectorEnv([_hopper] * n, autoreset_mode=mode),
        _library(),
        commitment=3,
        random_advisor=False,
    )
    per_env = gym.vector.SyncVectorEnv(
        [lambda: GuidedEnv(_hopper(), _library(), commitment=3, random_advisor=False)] * n,
        autoreset_mode=mode,
    )
    obs_a, info_a = batched.reset(seed=0)
    obs_b, info_b = per_env.reset(seed=0)
    rng = np.random.default_rng(0)
    keys = ("advice", "advice_valid", "commitment_left", "executed_action", "acted_by")
    for t in range(120):
        # a batch of N and N batches of one differ in the last bits of the MLP products
        np.testing.assert_allclose(obs_a, obs_b, rtol=1e-4, atol=1e-5)
        for key in keys:
            np.testing.assert_allclose(info_a[key], info_b[key], rtol=1e-4, atol=1e-5, err_msg=key)
        if t % 4 == 0:
            choice = [int(k) for k in rng.integers(-1, 2, size=n)]
            request_commitments(per_env, choice)
            for i, k in enumerate(choice):
                (batched.commit if k >= 0 else lambda e, *_: batched.cancel_commitment(e))([i], k)
        actions = rng.uniform(-1, 1, (n, HOPPER_ACT)).astype(np.float32)
        obs_a, _, term_a, trunc_a, info_a = batched.step(actions)
        obs_b, _, term_b, trunc_b, info_b = per_env.step(actions)
        np.testing.assert_array_equal(term_a | trunc_a, term_b | trunc_b)
        if mode == gym.vector.AutoresetMode.SAME_STEP and (term_a | trunc_a).any():
            done = term_a | trunc_a
            for key in keys:
                np.testing.assert_allclose(
                    info_a["final_info"][key][done],
                    info_b["final_info"][key][done],
                    rtol=1e-4,
                    atol=1e-5,
                    err_msg=f"final_info {key}",
                )
    counts = np.sum(per_env.get_attr("act_counts"), axis=0)
    np.testing.assert_array_equal(batched.act_counts.sum(axis=0), counts)
    assert counts[:2].sum() > 0
    batched.close()
    per_env.close()


def test_reset_infos_and_bad_arguments():
    envs = GuidedVectorEnv(gym.make_vec("Hopper-v5", num_envs=2), [constant("a", 0.1)])
    _, info = envs.reset(seed=0)
    assert info["advice"].shape == (2, 2, HOPPER_ACT)
    assert info["acted_by"].tolist() == [NO_ACTION] * 2 and np.isnan(info["executed_action"]).all()
    assert info["_advice"].all()
    with pytest.raises(ValueError, match="out of range"):
        envs.commit([0], 5)
    with pytest.raises(ValueError, match="commitment must be"):
        GuidedVectorEnv(gym.make_vec("Hopper-v5", num_envs=2), [constant("a", 0.1)], commitment=0)
    with pytest.raises(ValueError, match="at least one advisor"):
        GuidedVectorEnv(gym.make_vec("Hopper-v5", num_envs=2), [], random_advisor=False)
