"""The method table: one entry per method, DDPG as configured TD3, one default per choice."""

from __future__ import annotations

import csv

import gymnasium as gym
import numpy as np
import pytest

torch = pytest.importorskip("torch")

from adapters.cli import build_parser  # noqa: E402
from advice_gym import CallableAdvisor  # noqa: E402
from advice_gym.algorithms import (  # noqa: E402
    METHODS,
    TD3,
    AdviceConfig,
    AgentConfig,
    ConfigError,
    Method,
    Trainer,
    load_config,
    register_method,
)
from advice_gym.algorithms.methods import resolve, student_act  # noqa: E402

PENDULUM = gym.make("Pendulum-v1")


def _subcommand(parser, name):
    sub = next(a for a in parser._actions if a.dest == "command")
    return sub.choices[name]


def test_the_cli_and_the_configuration_take_their_choices_from_the_table():
    method = next(a for a in _subcommand(build_parser(), "train")._actions if a.dest == "method")
    assert list(method.choices) == list(METHODS)
    with pytest.raises(ConfigError, match=r"advice.method.*unknown method 'lea-q'"):
        resolve(load_config(overrides={"advice.method": "lea-q"}).advice)


def test_a_new_method_is_one_entry(tmp_path):
    """A toy method: DDPG that acts with the first advisor's advice half of the time."""

    def half_advice(agent, obs, info, guided, rng, advice):
        if rng.random() < 0.5:
            guided.commit(0)
        return agent.act(obs, rng)

    register_method(
        Method(
            "toy", "a toy", TD3, act=half_advice, uses_advisors=True, guided=True, min_advisors=1
        )
    )
    try:
        config = load_config(
            overrides={
                "env_id": "Pendulum-v1",
                "total_steps": 300,
                "eval_every": 300,
                "eval_episodes": 1,
                "out_dir": str(tmp_path),
                "progress": False,
                "tensorboard": False,
                "advice.method": "toy",
                "advice.commitment": 1,
                "agent.hidden_sizes": [16],
                "agent.batch_size": 32,
                "agent.warmup_steps": 100,
            }
        )
        zero = CallableAdvisor(lambda obs: np.zeros((len(obs), 1)), name="zero")
        result = Trainer(config, [zero]).run()
        (row,) = csv.DictReader(result.metrics_csv.open())
        assert 0.3 < float(row["acted_zero"]) < 0.7  # about half the steps after the warm-up
        no_random = config.advice.model_copy(update={"random_advisor": False})
        with pytest.raises(ValueError, match="needs at least 1 advisor"):
            Trainer(config.model_copy(update={"advice": no_random}), [])
    finally:
        del METHODS["toy"]


def test_a_method_that_takes_one_advisor_names_itself():
    one = Method(
        "single",
        "one advisor",
        TD3,
        act=student_act,
        uses_advisors=True,
        guided=True,
        random_advisor=False,
        min_advisors=1,
        max_advisors=1,
    )
    advisors = [CallableAdvisor(lambda o: o, name=n) for n in ("a", "b")]
    with pytest.raises(ValueError, match=r"'single' takes at most 1 advisor\(s\), got 2"):
        one.check(AdviceConfig(), advisors)


def test_the_random_advisor_counts_and_a_method_without_advice_takes_none():
    lea_v, none = METHODS["lea-v"], METHODS["none"]
    lea_v.check(AdviceConfig(), [])  # the random advisor alone is a library
    with pytest.raises(ValueError, match="needs at least 1 advisor"):
        lea_v.check(AdviceConfig(random_advisor=False), [])
    with pytest.raises(ValueError, match=r"'none' uses no advisors, but 1 were given \(a\)"):
        none.check(AdviceConfig(), ["a"])


def test_ddpg_is_td3_configured_by_a_preset():
    ddpg, td3 = AgentConfig(), AgentConfig(algorithm="td3")
    assert (ddpg.n_critics, ddpg.policy_delay, ddpg.target_policy_noise) == (1, 1, 0.0)
    assert (td3.n_critics, td3.policy_delay, td3.target_policy_noise) == (2, 2, 0.2)
    assert AgentConfig(algorithm="td3", policy_delay=3).policy_delay == 3  # explicit wins
    assert (
        len(TD3(3, PENDULUM.action_space, ddpg).critic(torch.zeros(1, 3), torch.zeros(1, 1))) == 1
    )
    assert len(TD3(3, PENDULUM.action_space, td3).critic(torch.zeros(1, 3), torch.zeros(1, 1))) == 2
    assert not hasattr(TD3(3, PENDULUM.action_space, ddpg), "td3")


def test_the_selection_critic_is_an_option_of_the_lea_methods_and_reaches_the_learner():
    for method in ("lea-v", "lea-p"):
        config = load_config(
            overrides={"advice.method": method, "advice.options.selection_critic": "online"}
        )
        options = METHODS[method].learner_options(config.advice, [])["options"]
        learner = METHODS[method].learner(
            3, PENDULUM.action_space, AgentConfig(), **{"options": options}
        )
        assert learner.options.selection_critic == "online"
    default = load_config(overrides={"advice.method": "lea-p"}).advice
    assert METHODS["lea-p"].learner_options(default, [])["options"].selection_critic == "target"
    with pytest.raises(ConfigError, match=r"advice\.options\.selection_critic"):
        resolve(AdviceConfig(method="lea-p", options={"selection_critic": "best"}))
    with pytest.raises(ConfigError, match=r"method 'ibrl': advice\.options\.selection_critic"):
        resolve(AdviceConfig(method="ibrl", options={"selection_critic": "online"}))
