"""RPL and A2T: their defining behaviour, exact resume, and both training regimes."""

from __future__ import annotations

import csv
import warnings
from pathlib import Path

import gymnasium as gym
import numpy as np
import pytest
from conftest import quick_train_args, swing_up

torch = pytest.importorskip("torch")

from adapters.cli import main  # noqa: E402
from advice_gym import CallableAdvisor  # noqa: E402
from advice_gym.algorithms import METHODS, Trainer, evaluate, load_config  # noqa: E402
from advice_gym.algorithms.common.checkpoint import load_checkpoint  # noqa: E402
from advice_gym.algorithms.composed import A2T, RPL  # noqa: E402


def _pd(obs: np.ndarray) -> np.ndarray:
    """Balances the pendulum near the top; useless for the swing-up."""
    angle = np.arctan2(obs[:, 1], obs[:, 0])
    return np.clip(-10.0 * angle - obs[:, 2], -2.0, 2.0)[:, None]


PD = CallableAdvisor(_pd, name="pd")
ANTI = CallableAdvisor(lambda obs: -_pd(obs), name="anti")
GOOD = CallableAdvisor(swing_up, name="good")
BAD = CallableAdvisor(lambda obs: -swing_up(obs), name="bad")


def _config(tmp_path, method, steps=2000, **extra):
    overrides = {
        "env_id": "Pendulum-v1",
        "total_steps": steps,
        "eval_every": steps,
        "eval_episodes": 2,
        "checkpoint_every": 500,
        "out_dir": str(tmp_path / method),
        "progress": False,
        "tensorboard": False,
        "advice.method": method,
        "agent.hidden_sizes": [64, 64],
        "agent.batch_size": 64,
        "agent.warmup_steps": 300,
        "agent.actor_lr": 1e-3,
        "agent.critic_lr": 1e-3,
        **extra,
    }
    return load_config(overrides=overrides)


def test_rpl_starts_at_the_base_policy():
    env = gym.make("Pendulum-v1")
    agent = Trainer(_config(Path("unused"), "rpl"), [PD]).agent
    assert isinstance(agent, RPL)

    class Base:
        def act(self, obs, rng=None):
            return np.clip(_pd(obs[None])[0], -2, 2).astype(np.float32)

    ours = evaluate(agent, env, episodes=3, seed=7)
    base = evaluate(Base(), env, episodes=3, seed=7)  # type: ignore[arg-type]
    np.testing.assert_allclose(ours, base, rtol=1e-6)
    assert agent.student_advisor("x") is None


def test_rpl_takes_exactly_one_advisor(tmp_path):
    with pytest.raises(ValueError, match=r"method 'rpl' takes at most 1 advisor\(s\), got 2"):
        Trainer(_config(tmp_path, "rpl"), [PD, ANTI])
    trainer = Trainer(_config(tmp_path, "rpl"), [PD])
    assert trainer.names == ["pd"]  # no random advisor is added to RPL's base


def test_rpl_learns_a_residual_and_logs_its_norm(tmp_path):
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        result = Trainer(_config(tmp_path, "rpl", 1500), [PD]).run()
    (row,) = csv.DictReader(result.metrics_csv.open())
    assert float(row["residual_norm"]) > 0
    assert result.student is None and result.checkpoint.exists()


@pytest.mark.slow
def test_a2t_attends_to_the_good_advisor_and_away_from_the_bad_one(tmp_path):
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        result = Trainer(_config(tmp_path, "a2t", 5000), [GOOD, BAD]).run()
    (row,) = csv.DictReader(result.metrics_csv.open())
    good, bad, base = (float(row[f"attention_{n}"]) for n in ("good", "bad", "base"))
    assert good + bad + base == pytest.approx(1.0, abs=1e-4)
    # From uniform weights (1/3 each): the bad advisor is dropped, the good one kept well
    # above it. The learned base network takes the largest share (see the docs' open details).
    # The margin depends on the CPU's rounding: good/bad is above 3 on an AMD EPYC of model 1
    # and 2.03 (0.224 against 0.110) on one of model 17, with AVX-512.
    assert bad < 0.15 and good > 1.5 * bad, (good, bad, base)


def test_a2t_starts_with_uniform_attention():
    agent = Trainer(_config(Path("unused"), "a2t"), [PD, ANTI]).agent
    assert isinstance(agent, A2T)
    obs = torch.zeros(4, 3)
    advice = torch.ones(4, 2, 1)
    _, weights = agent.actor(obs, advice, torch.ones(4, 2, dtype=torch.bool))
    np.testing.assert_allclose(weights.detach().numpy(), 1 / 3, rtol=1e-6)
    _, masked = agent.actor(obs, advice, torch.tensor([[True, False]] * 4))
    assert masked[:, 1].eq(0).all()  # an invalid advisor gets no weight


def _checkpoint_state(out_dir):
    state = load_checkpoint(out_dir / "checkpoint.pt")
    return {k: v.numpy() for k, v in state["agent"]["actor"].items()}, state["rows"]


@pytest.mark.parametrize(("method", "advisors"), [("rpl", [PD]), ("a2t", [PD, ANTI])])
def test_interrupted_and_resumed_runs_match(tmp_path, method, advisors):
    extra = {"eval_every": 500, "checkpoint_every": 600}
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        Trainer(_config(tmp_path / "a", method, 1600, **extra), advisors).run()
        config = _config(tmp_path / "b", method, 1600, **extra)
        Trainer(config, advisors).run(stop_after_steps=1300)  # "crashes" after a checkpoint
        Trainer(config, advisors).run()
    weights_a, rows_a = _checkpoint_state(tmp_path / "a" / method)
    weights_b, rows_b = _checkpoint_state(tmp_path / "b" / method)
    drop = {"steps_per_s"}
    assert [{k: v for k, v in r.items() if k not in drop} for r in rows_a] == [
        {k: v for k, v in r.items() if k not in drop} for r in rows_b
    ]
    for name, value in weights_a.items():
        np.testing.assert_array_equal(value, weights_b[name])


@pytest.mark.parametrize("preset", ["modern", "authors"])
@pytest.mark.parametrize("method", sorted(METHODS))
def test_both_presets_run_every_method(tmp_path, preset, method):
    entry = METHODS[method]
    advisors = [] if not entry.uses_advisors else [PD] if entry.max_advisors == 1 else [PD, ANTI]
    extra = {"preset": preset, "agent.train_freq": 100, "agent.gradient_steps": 20}
    if method == "finetune":
        pytest.importorskip("torch")
        from advice_gym.algorithms import TD3, AgentConfig

        teacher = TD3(3, gym.make("Pendulum-v1").action_space, AgentConfig(hidden_sizes=(64, 64)))
        advisors = [teacher.actor.to_advisor("teacher")]
        extra["advice.options.advisor"] = "teacher"
    config = _config(tmp_path, method, 600, **extra)
    trainer = Trainer(config, advisors)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        result = trainer.run()
    assert result.steps == 600
    assert trainer.agent.updates == (600 - 300) // 100 * 20  # the update schedule
    if preset == "authors":
        assert isinstance(trainer.agent.critic_optimizer, torch.optim.RMSprop)
        assert "random" not in trainer.names


def test_the_authors_preset_is_their_regime():
    agent = load_config(overrides={"preset": "authors"}).agent
    assert (agent.optimizer, agent.actor_lr, agent.max_grad_norm) == ("rmsprop", 1e-3, 0.5)
    assert (agent.exploration_noise, agent.epsilon) == (0.2, 0.2)
    assert (agent.train_freq, agent.gradient_steps) == (10_000, 1000)
    overridden = load_config(overrides={"preset": "authors", "agent.epsilon": 0.0}).agent
    assert overridden.epsilon == 0.0 and overridden.optimizer == "rmsprop"


@pytest.mark.parametrize("method", ["rpl", "a2t"])
def test_cli_trains_the_baselines_on_hopper_with_zoo_advisors(tmp_path, method):
    args = ["--zoo", "Hopper"] if method == "a2t" else []
    if method == "rpl":
        from advice_gym.zoo import zoo_files

        args = ["--advisor", str(zoo_files("Hopper")[0])]
    code = main(
        [
            "train",
            "--env-id",
            "Hopper-v5",
            "--method",
            method,
            *args,
            *quick_train_args(str(tmp_path), steps=300, warmup=100, hidden="[32]"),
        ]
    )
    assert code == 0
    (row,) = csv.DictReader((tmp_path / "metrics.csv").open())
    assert ("residual_norm" if method == "rpl" else "attention_base") in row


@pytest.mark.parametrize("method", ["rpl", "a2t"])
def test_cli_trains_the_baselines_on_a_dm_control_task(tmp_path, method):
    pytest.importorskip("shimmy")
    code = main(
        [
            "train",
            "--env-id",
            "dm_control/cartpole-balance-v0",
            "--method",
            method,
            "--advisor",
            "random",
            *quick_train_args(str(tmp_path), steps=200, warmup=50, hidden="[32]"),
        ]
    )
    assert code == 0


def test_an_rpl_checkpoint_of_the_earlier_layout_loads():
    """RPL's residual once kept its scale as ``half_range``; such a state still loads."""
    import torch

    from advice_gym.algorithms.composed import ResidualActor

    space = gym.spaces.Box(-2.0, 2.0, (1,), np.float32)
    actor = ResidualActor(3, space, (8,))
    with torch.no_grad():
        for parameter in actor.parameters():
            parameter.normal_()
    old = {k: v for k, v in actor.state_dict().items() if not k.startswith("action_")}
    old["half_range"] = torch.tensor([2.0])
    loaded = ResidualActor(3, space, (8,))
    loaded.load_state_dict(old)
    x = torch.randn(5, 3)
    torch.testing.assert_close(loaded(x), actor(x), rtol=0, atol=0)
    assert float(loaded.action_bias) == 0.0 and float(loaded.action_scale) == 2.0
