"""GuidedEnv on real MuJoCo tasks: advice, commitment, counts, bad input, seeding, vector envs."""

from __future__ import annotations

import warnings

import gymnasium as gym
import numpy as np
import pytest
from conftest import HOPPER_ACT, constant, make_mlp
from gymnasium import spaces
from gymnasium.utils.env_checker import check_env

from advice_gym import (
    AGENT,
    NO_ACTION,
    AdvisorError,
    CallableAdvisor,
    GuidedEnv,
    RandomAdvisor,
    request_commitments,
)

ADDED_KEYS = {"advice", "advice_valid", "commitment_left", "executed_action", "acted_by"}


def test_spaces_unchanged_and_advice_in_reset_and_step_info(hopper):
    env = GuidedEnv(hopper, [constant("half", 0.5), make_mlp("mlp")])
    assert env.observation_space == hopper.observation_space
    assert env.action_space == hopper.action_space
    obs, info = env.reset(seed=0)
    assert env.advisor_names == ("half", "mlp", "random")
    assert info["advice"].shape == (3, HOPPER_ACT) and info["advice"].dtype == np.float32
    np.testing.assert_allclose(info["advice"][0], 0.5)
    # float32 advice: an absolute tolerance too, for components near 0 (actions are O(1))
    close = {"rtol": 1e-5, "atol": 1e-6}
    np.testing.assert_allclose(info["advice"][1], make_mlp("mlp")(obs[None])[0], **close)
    env.action_space.seed(0)
    obs, *_, info = env.step(env.action_space.sample())
    assert set(info) >= ADDED_KEYS
    np.testing.assert_allclose(info["advice"][1], make_mlp("mlp")(obs[None])[0], **close)


def test_added_info_keys_are_fixed_shape_and_public(hopper):
    """What the wrapper adds to the env's own info (found by stepping both alike) is the
    documented set, public, and of one shape at every step."""
    env = GuidedEnv(hopper, [constant("a", 0.1)])
    _, reset_info = env.reset(seed=1)
    hopper.reset(seed=1)
    shapes = {}
    for _ in range(3):
        action = env.action_space.sample()
        _, _, _, _, info = env.step(action)
        _, _, _, _, plain = hopper.step(action)
        added = set(info) - set(plain)
        assert added == ADDED_KEYS
        assert not [key for key in added if key.startswith("_")]
        for key in added:
            shapes.setdefault(key, np.asarray(info[key]).shape)
            assert np.asarray(info[key]).shape == shapes[key]
    assert np.asarray(reset_info["advice"]).shape == shapes["advice"]


def test_advice_is_clipped_to_action_space(hopper):
    env = GuidedEnv(hopper, [constant("too-big", 7.0), constant("too-small", -7.0)])
    _, info = env.reset(seed=0)
    np.testing.assert_array_equal(info["advice"][0], hopper.action_space.high)
    np.testing.assert_array_equal(info["advice"][1], hopper.action_space.low)


def test_advisor_action_bounds_are_rescaled_to_env_bounds(hopper):
    wide = CallableAdvisor(
        lambda o: np.full((len(o), 3), 2.0), name="wide", action_space=spaces.Box(-4.0, 4.0, (3,))
    )
    unit = make_mlp("unit", action_space=spaces.Box(0.0, 1.0, (3,)), output_activation="sigmoid")
    env = GuidedEnv(hopper, [wide, unit], random_advisor=False)
    obs, info = env.reset(seed=0)
    np.testing.assert_allclose(info["advice"][0], 0.5)  # 2 in [-4, 4] -> 0.5 in [-1, 1]
    raw = unit(obs[None])[0]
    np.testing.assert_allclose(info["advice"][1], 2 * raw - 1, atol=1e-6)


def test_random_advisor_on_by_default_and_optional(hopper):
    assert GuidedEnv(hopper, [constant("a", 0.0)]).advisor_names[-1] == "random"
    env = GuidedEnv(hopper, [constant("a", 0.0)], random_advisor=False)
    assert env.advisor_names == ("a",)


def test_agent_that_never_commits_is_never_overridden(hopper):
    env = GuidedEnv(hopper, [constant("a", 0.9)])
    env.reset(seed=0)
    for _ in range(50):
        action = env.action_space.sample()
        _, _, terminated, truncated, info = env.step(action)
        assert info["acted_by"] == AGENT
        np.testing.assert_array_equal(info["executed_action"], action.astype(np.float32))
        if terminated or truncated:
            env.reset()
    assert env.follow_counts() == {"a": 0, "random": 0, "agent": 50}


def test_commitment_executes_advice_for_c_steps_then_returns_control(hopper):
    env = GuidedEnv(hopper, [constant("push", 0.3)], commitment=4)
    _, info = env.reset(seed=0)
    env.commit("push")
    acted, left = [], []
    for _ in range(6):
        _, _, _, _, info = env.step(np.full(3, -1.0, dtype=np.float32))
        acted.append(int(info["acted_by"]))
        left.append(int(info["commitment_left"]))
        if acted[-1] == 0:
            np.testing.assert_allclose(info["executed_action"], 0.3)
        else:
            np.testing.assert_allclose(info["executed_action"], -1.0)
    assert acted == [0, 0, 0, 0, AGENT, AGENT]
    assert left == [3, 2, 1, 0, 0, 0]
    assert env.follow_counts()["push"] == 4 and env.follow_counts()["agent"] == 2


def test_committed_random_advisor_executes_the_advice_it_showed(hopper):
    env = GuidedEnv(hopper, [constant("a", 0.0)], commitment=3)
    _, info = env.reset(seed=3)
    k = env.advisor_index("random")
    for _ in range(3):
        shown = info["advice"][k].copy()
        env.commit(k)
        _, _, _, _, info = env.step(env.action_space.sample())
        np.testing.assert_array_equal(info["executed_action"], shown)


def test_executed_transition_is_the_advisors(hopper):
    """An off-policy agent must store what was executed: compare with a bare replay."""
    env = GuidedEnv(gym.make("Hopper-v5"), [make_mlp("mlp")], commitment=5)
    env.reset(seed=11)
    env.commit("mlp")
    executed = []
    for _ in range(5):
        obs, reward, *_, info = env.step(np.zeros(3, dtype=np.float32))
        executed.append((info["executed_action"], obs, reward))
    hopper.reset(seed=11)
    for action, obs, reward in executed:
        bare_obs, bare_reward, *_ = hopper.step(action)
        np.testing.assert_allclose(bare_obs, obs)
        assert bare_reward == pytest.approx(reward)


def test_commitment_ends_with_the_episode():
    env = GuidedEnv(gym.make("Hopper-v5", max_episode_steps=3), [constant("a", 0.2)], commitment=10)
    env.reset(seed=0)
    env.commit("a")
    for _ in range(3):
        _, _, _, truncated, info = env.step(env.action_space.sample())
    assert truncated and info["commitment_left"] == 0 and env.committed_advisor is None
    env.reset()
    _, _, _, _, info = env.step(env.action_space.sample())
    assert info["acted_by"] == AGENT


def test_reset_cancels_commitment_and_cancel_commitment(hopper):
    env = GuidedEnv(hopper, [constant("a", 0.2)])
    env.reset(seed=0)
    env.commit(0)
    env.reset()
    assert env.committed_advisor is None
    env.commit(0)
    env.cancel_commitment()
    _, _, _, _, info = env.step(env.action_space.sample())
    assert info["acted_by"] == AGENT


def test_commit_rejects_unknown_advisors(hopper):
    env = GuidedEnv(hopper, [constant("a", 0.2)])
    env.reset(seed=0)
    with pytest.raises(ValueError, match="no advisor named 'b'"):
        env.commit("b")
    with pytest.raises(ValueError, match="out of range"):
        env.commit(5)
    with pytest.raises(TypeError):
        env.commit(1.5)  # type: ignore[arg-type]


# ----------------------------------------------------------------------------- constructor
@pytest.mark.parametrize(
    ("kwargs", "message"),
    [
        ({"advisors": [], "random_advisor": False}, "at least one advisor"),
        ({"advisors": [constant("a", 0), constant("a", 1)]}, "duplicate advisor name 'a'"),
        ({"advisors": [constant("random", 0)]}, "random_advisor=False"),
        ({"advisors": [constant("agent", 0)]}, "reserved"),
        ({"advisors": [constant("a", 0)], "commitment": 0}, "commitment must be >= 1"),
        ({"advisors": [constant("a", 0)], "commitment": 2.5}, "commitment must be an integer"),
        ({"advisors": [constant("a", 0)], "on_advisor_error": "ignore"}, "on_advisor_error"),
        (
            {
                "advisors": [
                    CallableAdvisor(np.tanh, name="t", action_space=spaces.Box(-1, 1, (2,)))
                ]
            },
            r"advisor 't'.*shape \(2,\).*shape \(3,\)",
        ),
        (
            {
                "advisors": [
                    CallableAdvisor(
                        np.tanh, name="u", action_space=spaces.Box(-np.inf, np.inf, (3,))
                    )
                ]
            },
            "advisor 'u'.*not all finite",
        ),
    ],
)
def test_constructor_rejects_bad_arguments(hopper, kwargs, message):
    with pytest.raises(ValueError, match=message):
        GuidedEnv(hopper, **kwargs)


def test_constructor_rejects_non_advisors_and_discrete_actions(hopper):
    with pytest.raises(TypeError, match=r"index 0.*Advisor protocol"):
        GuidedEnv(hopper, [lambda obs: obs])  # type: ignore[list-item]
    with pytest.raises(ValueError, match="Box"):
        GuidedEnv(gym.make("CartPole-v1"), [constant("a", 0, dim=1)])


# ----------------------------------------------------------------------------- bad advisors
def _bad(kind: str) -> CallableAdvisor:
    def fn(obs):
        if kind == "shape":
            return np.zeros((len(obs), 2))
        if kind == "nan":
            return np.full((len(obs), 3), np.nan)
        if kind == "inf":
            return np.full((len(obs), 3), np.inf)
        raise RuntimeError("model exploded")

    return CallableAdvisor(fn, name=f"bad-{kind}")


@pytest.mark.parametrize(
    ("kind", "message"),
    [
        ("shape", r"'bad-shape'.*shape \(1, 2\), expected \(1, 3\).*batch of shape \(1, 11\)"),
        ("nan", r"'bad-nan'.*non-finite.*batch of shape \(1, 11\)"),
        ("inf", r"'bad-inf'.*non-finite"),
        ("raise", r"'bad-raise'.*raised RuntimeError: model exploded.*\(1, 11\)"),
    ],
)
def test_failing_advisor_raises_a_clear_error(hopper, kind, message):
    env = GuidedEnv(hopper, [constant("ok", 0.0), _bad(kind)])
    with pytest.raises(AdvisorError, match=message) as caught:
        env.reset(seed=0)
    assert caught.value.advisor == f"bad-{kind}" and caught.value.index == 1


def test_failing_mlp_in_a_stack_is_named(hopper):
    good = make_mlp("good")
    broken = make_mlp("broken", seed=1)
    broken.weights[0][0, 0] = np.nan  # corrupted after construction checks
    env = GuidedEnv(hopper, [good, broken])
    with pytest.raises(AdvisorError, match=r"'broken' \(index 1\).*non-finite"):
        env.reset(seed=0)


def test_mask_policy_keeps_the_run_going(hopper):
    flaky_calls = {"n": 0}

    def flaky(obs):
        flaky_calls["n"] += 1
        if flaky_calls["n"] % 2 == 0:
            raise RuntimeError("transient")
        return np.full((len(obs), 3), 0.25)

    env = GuidedEnv(
        hopper, [constant("ok", 0.1), CallableAdvisor(flaky, name="flaky")], on_advisor_error="mask"
    )
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        _, info = env.reset(seed=0)
        valid = [bool(info["advice_valid"][1])]
        for _ in range(5):
            _, _, _, _, info = env.step(env.action_space.sample())
            valid.append(bool(info["advice_valid"][1]))
            if not info["advice_valid"][1]:
                np.testing.assert_array_equal(info["advice"][1], 0.0)  # middle of [-1, 1]
    assert valid == [True, False, True, False, True, False]
    assert env.failure_counts.tolist() == [0, 3, 0]
    assert sum("flaky" in str(w.message) for w in caught) == 1  # warned once
    assert bool(info["advice_valid"][0])


def test_masked_advisor_cannot_be_committed_and_ends_a_commitment(hopper):
    calls = {"n": 0}

    def dies_after_reset(obs):
        calls["n"] += 1
        if calls["n"] > 1:
            return np.full((len(obs), 3), np.nan)
        return np.full((len(obs), 3), 0.5)

    env = GuidedEnv(
        hopper, [CallableAdvisor(dies_after_reset, name="d")], commitment=5, on_advisor_error="mask"
    )
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        env.reset(seed=0)
        env.commit("d")
        _, _, _, _, info = env.step(env.action_space.sample())  # executes d, then d fails
        assert info["acted_by"] == 0 and not info["advice_valid"][0]
        assert env.committed_advisor is None
        with pytest.raises(ValueError, match="masked"):
            env.commit("d")
        _, _, _, _, info = env.step(env.action_space.sample())
        assert info["acted_by"] == AGENT


# ----------------------------------------------------------------------------- gym conventions
def test_check_env_passes():
    env = GuidedEnv(gym.make("Hopper-v5"), [make_mlp("mlp"), constant("a", 0.3)])
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        check_env(env, skip_render_check=True)


def _rollout(seed: int, commit_every: int = 7) -> list[tuple[np.ndarray, ...]]:
    env = GuidedEnv(gym.make("Hopper-v5"), [make_mlp("mlp"), constant("a", 0.3)], commitment=3)
    obs, info = env.reset(seed=seed)
    env.action_space.seed(seed)
    out = [(obs, info["advice"])]
    for t in range(60):
        if t % commit_every == 0:
            env.commit(t % env.num_advisors)
        obs, reward, terminated, truncated, info = env.step(env.action_space.sample())
        out.append((obs, info["advice"], np.float64(reward), info["executed_action"]))
        if terminated or truncated:
            obs, info = env.reset()
    return out


def test_same_seed_gives_identical_advice_and_transitions():
    first, second, other = _rollout(5), _rollout(5), _rollout(6)
    for a, b in zip(first, second, strict=True):
        for x, y in zip(a, b, strict=True):
            np.testing.assert_array_equal(x, y)
    random_row = -1
    assert not np.array_equal(first[0][1][random_row], other[0][1][random_row])


def _guided_hopper() -> GuidedEnv:
    return GuidedEnv(gym.make("Hopper-v5"), [make_mlp("mlp"), constant("a", 0.3)])


@pytest.mark.parametrize("vector_cls", [gym.vector.SyncVectorEnv, gym.vector.AsyncVectorEnv])
@pytest.mark.parametrize(
    "mode", [gym.vector.AutoresetMode.NEXT_STEP, gym.vector.AutoresetMode.SAME_STEP]
)
def test_vector_envs_batch_the_advice(vector_cls, mode):
    envs = vector_cls([_guided_hopper for _ in range(3)], autoreset_mode=mode)
    try:
        obs, info = envs.reset(seed=0)
        assert info["advice"].shape == (3, 3, HOPPER_ACT)
        request_commitments(envs, ["a", None, AGENT])
        saw_done = False
        for t in range(80):
            obs, _, terminated, truncated, info = envs.step(envs.action_space.sample())
            assert info["advice"].shape == (3, 3, HOPPER_ACT)
            if t == 0:
                assert info["acted_by"].tolist() == [1, AGENT, AGENT]
                np.testing.assert_allclose(info["executed_action"][0], 0.3)
            # the advice always belongs to the observation returned with it
            expected = np.stack([make_mlp("mlp")(o[None])[0] for o in obs])
            np.testing.assert_allclose(
                info["advice"][:, 0], np.clip(expected, -1, 1), rtol=1e-5, atol=1e-6
            )
            saw_done |= bool(np.any(terminated | truncated))
        assert saw_done  # the autoreset path was exercised
    finally:
        envs.close()


def test_dm_control_walker_with_flattened_observations():
    shimmy = pytest.importorskip("shimmy")
    gym.register_envs(shimmy)
    base = gym.wrappers.FlattenObservation(gym.make("dm_control/walker-run-v0"))
    mlp = make_mlp("walker-mlp", sizes=(24, 16, 6))
    env = GuidedEnv(base, [mlp], commitment=2)
    obs, info = env.reset(seed=0)
    assert obs.shape == (24,) and info["advice"].shape == (2, 6)
    np.testing.assert_allclose(info["advice"][0], mlp(obs[None])[0], rtol=1e-5, atol=1e-6)
    env.commit(0)
    _, _, _, _, info = env.step(env.action_space.sample())
    assert info["acted_by"] == 0
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        check_env(env, skip_render_check=True)


def test_dm_control_dict_observations_through_an_advisor_transform():
    shimmy = pytest.importorskip("shimmy")
    gym.register_envs(shimmy)
    from advice_gym import FlattenDict

    order = ["orientations", "height", "velocity"]  # dm_control's own order
    mlp = make_mlp("walker-mlp", sizes=(24, 16, 6), observation_transform=FlattenDict(order))
    env = GuidedEnv(gym.make("dm_control/walker-run-v0"), [mlp])
    obs, info = env.reset(seed=0)
    flat = np.concatenate([np.atleast_1d(obs[k]) for k in order])[None]
    np.testing.assert_allclose(
        info["advice"][0], make_mlp("m", sizes=(24, 16, 6))(flat)[0], rtol=1e-5
    )


def test_random_advisor_rows_follow_reset_seed(hopper):
    env = GuidedEnv(hopper, [RandomAdvisor(hopper.action_space, name="r2")])
    _, a = env.reset(seed=9)
    _, b = env.reset(seed=9)
    np.testing.assert_array_equal(a["advice"], b["advice"])
    assert not np.array_equal(a["advice"][0], a["advice"][1])  # independent streams


def test_reset_info_carries_every_step_key_with_values_no_advisor_has(hopper):
    env = GuidedEnv(hopper, [constant("a", 0.1)])
    _, reset_info = env.reset(seed=0)
    _, _, _, _, step_info = env.step(env.action_space.sample())
    added = set(step_info) & ADDED_KEYS
    assert added <= set(reset_info)
    assert reset_info["acted_by"] == NO_ACTION
    assert step_info["acted_by"] == AGENT  # no commitment: the agent acted
    env.commit(0)
    _, _, _, _, followed = env.step(env.action_space.sample())
    assert followed["acted_by"] == 0
    assert NO_ACTION not in (step_info["acted_by"], followed["acted_by"])  # never what acts
    assert np.isnan(reset_info["executed_action"]).all()
    assert reset_info["executed_action"].shape == step_info["executed_action"].shape


def _short_guided_hopper() -> GuidedEnv:
    return GuidedEnv(
        gym.wrappers.TimeLimit(gym.make("Hopper-v5"), max_episode_steps=9),
        [make_mlp("mlp"), constant("a", 0.3)],
        commitment=3,
    )


def _count_acted_by(acted_by: np.ndarray, counts: np.ndarray, mask: np.ndarray) -> None:
    """Add the steps of ``acted_by`` (one entry per env, masked) to ``counts`` (K + 1,)."""
    for value in np.asarray(acted_by)[mask]:
        if value >= AGENT:  # NO_ACTION (-2) marks a reset's info: nothing was executed
            counts[value] += 1  # AGENT (-1) is the last slot, as in act_counts


@pytest.mark.parametrize("vector_cls", [gym.vector.SyncVectorEnv, gym.vector.AsyncVectorEnv])
@pytest.mark.parametrize(
    "mode", [gym.vector.AutoresetMode.NEXT_STEP, gym.vector.AutoresetMode.SAME_STEP]
)
def test_acted_by_counts_equal_act_counts_over_many_autoresets(vector_cls, mode):
    envs = vector_cls([_short_guided_hopper for _ in range(3)], autoreset_mode=mode)
    counts = np.zeros(3 + 1, dtype=np.int64)
    resets = 0
    try:
        envs.reset(seed=0)
        rng = np.random.default_rng(0)
        for t in range(200):
            if t % 4 == 0:
                request_commitments(envs, [int(k) for k in rng.integers(-1, 3, size=3)])
            _, _, terminated, truncated, info = envs.step(envs.action_space.sample())
            done = terminated | truncated
            assert info["_acted_by"].all()  # every info has the key: no filled-in zeros
            if mode == gym.vector.AutoresetMode.SAME_STEP and done.any():
                # the finished steps' own infos; the infos in their place are the resets'
                _count_acted_by(info["final_info"]["acted_by"], counts, done)
                _count_acted_by(info["acted_by"], counts, ~done)
            else:
                _count_acted_by(info["acted_by"], counts, np.ones(3, dtype=bool))
            resets += int(done.sum())
        expected = np.sum(envs.get_attr("act_counts"), axis=0)
    finally:
        envs.close()
    assert resets >= 40  # many autoresets
    np.testing.assert_array_equal(counts, expected)
    assert counts[:3].sum() > 0 and counts[-1] > 0
