"""AdvisorLibrary: batched evaluation, what advice means across action bounds, failures."""

from __future__ import annotations

import gymnasium as gym
import numpy as np
import pytest
from conftest import HOPPER_ACT, HOPPER_OBS, constant, make_mlp
from gymnasium import spaces

from advice_gym import CallableAdvisor, GuidedEnv, MLPAdvisor, RandomAdvisor
from advice_gym.advisors.library import AdvisorLibrary
from advice_gym.errors import AdvisorError

BOX = spaces.Box(-1.0, 1.0, (HOPPER_ACT,))


def test_a_batch_of_observations_equals_one_at_a_time():
    library = AdvisorLibrary(
        [make_mlp("a", seed=1), make_mlp("b", seed=2), constant("c", 0.25)], BOX
    )
    observations = np.random.default_rng(0).normal(size=(8, HOPPER_OBS)).astype(np.float32)
    advice, valid = library(observations)
    assert advice.shape == (8, 3, HOPPER_ACT) and valid.shape == (8, 3) and valid.all()
    for n, obs in enumerate(observations):
        one, one_valid = library(obs[None])
        np.testing.assert_allclose(advice[n], one[0], rtol=1e-6, atol=1e-6)
        assert one_valid.all()
    np.testing.assert_allclose(advice[:, 2], 0.25)


def test_non_finite_rows_are_masked_per_observation_with_the_mask_policy():
    def half_bad(obs):
        out = np.zeros((len(obs), HOPPER_ACT))
        out[obs[:, 0] > 0] = np.nan
        return out

    library = AdvisorLibrary(
        [CallableAdvisor(half_bad, name="half"), constant("ok", 0.5)], BOX, on_error="mask"
    )
    observations = np.zeros((4, HOPPER_OBS))
    observations[[1, 3], 0] = 1.0
    with pytest.warns(UserWarning, match="'half' .*non-finite"):
        advice, valid = library(observations)
    assert valid[:, 0].tolist() == [True, False, True, False] and valid[:, 1].all()
    np.testing.assert_array_equal(advice[1, 0], 0.0)  # the middle of the bounds
    assert library.failure_counts.tolist() == [1, 0]


def test_error_message_says_what_the_advisor_did():
    def boom(obs):
        raise RuntimeError("model exploded")

    library = AdvisorLibrary([CallableAdvisor(boom, name="bad")], BOX)
    with pytest.raises(AdvisorError) as caught:
        library(np.zeros((1, HOPPER_OBS)))
    message = str(caught.value)
    assert message.startswith("advisor 'bad' (index 0) raised RuntimeError: model exploded")
    assert "returned raised" not in message


# ------------------------------------------------------------------ the action-bounds rule
WIDE = spaces.Box(-2.0, 2.0, (1,))
NARROW = spaces.Box(-1.0, 1.0, (1,))


def _tanh_unit(source: spaces.Box | None) -> MLPAdvisor:
    """A 1-d tanh network whose raw output is 0.8 for every observation."""
    return MLPAdvisor(
        [np.zeros((3, 1))],
        [np.array([np.arctanh(0.8)])],
        name="unit",
        action_space=spaces.Box(-1.0, 1.0, (1,)),
        source_action_space=source,
    )


@pytest.mark.parametrize(
    ("source", "target", "expected"),
    [
        (WIDE, WIDE, 1.6),  # the source's own units
        (NARROW, WIDE, 0.8),  # not stretched onto the wider target
        (WIDE, NARROW, 1.0),  # 1.6 on the source, clipped to the target's bound
        (None, WIDE, 1.6),  # no source named: the source is taken to have the target's bounds
    ],
)
def test_advice_is_the_source_action_clipped_to_the_target(source, target, expected):
    advice, _ = AdvisorLibrary([_tanh_unit(source)], target)(np.zeros((2, 3)))
    np.testing.assert_allclose(advice[:, 0, 0], expected, rtol=1e-6)


def test_physical_advice_is_clipped_not_rescaled():
    torque = CallableAdvisor(
        lambda o: np.full((len(o), 1), 1.5), name="t", source_action_space=WIDE
    )
    advice, _ = AdvisorLibrary([torque], spaces.Box(-4.0, 4.0, (1,)))(np.zeros((1, 3)))
    assert float(advice[0, 0, 0]) == 1.5


def test_a_source_with_another_action_shape_is_rejected():
    wrong = CallableAdvisor(lambda o: o, name="w", source_action_space=spaces.Box(-1, 1, (2,)))
    with pytest.raises(ValueError, match=r"'w'.*shape \(2,\).*\(1,\)"):
        AdvisorLibrary([wrong], NARROW)


def test_random_advisor_stays_in_bounds_without_clipping_cost():
    library = AdvisorLibrary([RandomAdvisor(BOX, seed=0)], BOX)
    assert not library._needs_clip
    advice, _ = library(np.zeros((500, HOPPER_OBS)))
    assert np.all(np.abs(advice) <= 1.0)


def test_guided_env_uses_the_same_library_object():
    env = GuidedEnv(gym.make("Hopper-v5"), [make_mlp("m")])
    obs, info = env.reset(seed=0)
    advice, _ = env.library(obs[None])
    np.testing.assert_allclose(info["advice"][0], advice[0, 0])
    assert env.library.names == env.advisor_names == ("m", "random")
