"""The trainer on real tasks: learning, LEA-V's target, LEA-P's loss, exact resume, configs."""

from __future__ import annotations

import csv
import json
import time
import warnings

import gymnasium as gym
import numpy as np
import pytest

torch = pytest.importorskip("torch")

from conftest import pendulum_config  # noqa: E402

from advice_gym import CallableAdvisor, GuidedEnv, load_actor  # noqa: E402
from advice_gym.algorithms import (  # noqa: E402
    LEAP,
    LEAV,
    TD3,
    ConfigError,
    Trainer,
    TrainingDivergedError,
    load_config,
)
from advice_gym.algorithms.common.buffer import ReplayBuffer  # noqa: E402
from advice_gym.algorithms.common.config import AgentConfig  # noqa: E402
from advice_gym.algorithms.evaluation import evaluate  # noqa: E402
from advice_gym.algorithms.lea import LEAPOptions  # noqa: E402
from advice_gym.algorithms.methods import resolve  # noqa: E402

RANDOM_PENDULUM = -1200.0  # a uniform random policy's return on Pendulum-v1 is about this


def _swing_free_pd(obs: np.ndarray) -> np.ndarray:
    """A balancing PD controller: good near the top, useless for the swing-up."""
    angle = np.arctan2(obs[:, 1], obs[:, 0])
    return np.clip(-10.0 * angle - obs[:, 2], -2.0, 2.0)[:, None]


def _pendulum_config(tmp_path, method: str, steps: int = 5000, **extra):
    return pendulum_config(tmp_path / method, method, steps, **extra)


@pytest.mark.parametrize(
    ("method", "steps", "extra"),
    [
        ("none", 5000, {}),
        ("none", 8000, {"agent.algorithm": "td3"}),
        ("lea-v", 5000, {}),
        ("lea-p", 5000, {}),
        ("lea-v", 5000, {"agent.acting": "numpy"}),
    ],
    ids=["ddpg", "td3", "lea-v", "lea-p", "lea-v-numpy-acting"],
)
@pytest.mark.slow
def test_each_algorithm_learns_pendulum(tmp_path, method, steps, extra):
    advisors = [CallableAdvisor(_swing_free_pd, name="pd")] if method != "none" else []
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        result = Trainer(_pendulum_config(tmp_path, method, steps, **extra), advisors).run()
    assert result.final_return > RANDOM_PENDULUM + 600, result.final_return
    rows = list(csv.DictReader(result.metrics_csv.open()))
    assert rows[-1]["step"] == str(steps)
    if method.startswith("lea"):
        shares = [float(rows[-1][k]) for k in ("acted_pd", "acted_random", "acted_student")]
        assert sum(shares) == pytest.approx(1.0, abs=1e-3) and shares[0] > 0  # advice was used
    student = load_actor(result.student)
    assert student.metadata["training_steps"] == steps


def test_numpy_acting_computes_torchs_numbers_from_the_live_weights():
    space = gym.spaces.Box(-2.0, 2.0, (2,), np.float32)
    torch.manual_seed(0)
    by_torch = TD3(5, space, AgentConfig(algorithm="td3", hidden_sizes=(32, 32)))
    by_numpy = TD3(5, space, AgentConfig(algorithm="td3", hidden_sizes=(32, 32), acting="numpy"))
    by_numpy.load_state_dict(by_torch.state_dict())
    rng = np.random.default_rng(0)
    obs = rng.normal(size=(4, 5)).astype(np.float32)
    actions = rng.uniform(-2, 2, (4, 2)).astype(np.float32)

    def agree() -> None:
        for which in ("online", "target"):
            np.testing.assert_allclose(
                by_numpy.policy_mean(obs[0], which), by_torch.policy_mean(obs[0], which), atol=1e-5
            )
            np.testing.assert_allclose(
                by_numpy.first_critic_values(obs, actions, which),
                by_torch.first_critic_values(obs, actions, which),
                rtol=1e-5,
                atol=1e-5,
            )

    agree()
    before = by_numpy.policy_mean(obs[0]).copy()
    buffer = ReplayBuffer(100, 5, 2)
    for i in range(100):
        buffer.add(obs[i % 4], actions[i % 4], float(i % 3), obs[(i + 1) % 4], False)
    for i in range(4):  # updates change the weights in place: the numpy views follow
        batch = buffer.sample(32, np.random.default_rng(i))
        for agent in (by_torch, by_numpy):
            torch.manual_seed(i)  # the same target noise
            agent.update(batch)
    assert not np.allclose(by_numpy.policy_mean(obs[0]), before)
    agree()
    action = by_numpy.act(obs[0], rng=np.random.default_rng(3))
    assert action.dtype == np.float32 and np.all(np.abs(action) <= 2.0)


def test_finetuning_starts_from_the_advisor(tmp_path):
    source = TD3(3, gym.make("Pendulum-v1").action_space, AgentConfig(hidden_sizes=(64, 64)))
    advisor = source.actor.to_advisor("teacher")
    config = _pendulum_config(
        tmp_path, "finetune", steps=600, **{"advice.options.advisor": "teacher"}
    )
    trainer = Trainer(config, [advisor])
    obs = np.random.default_rng(0).normal(size=(4, 3)).astype(np.float32)
    with torch.no_grad():
        ours = trainer.agent.actor(torch.from_numpy(obs)).numpy()
    np.testing.assert_allclose(ours, 2 * advisor(obs), atol=1e-5)  # Pendulum's bounds are +-2


def _filled_buffer(k: int, lea_v: bool) -> tuple[ReplayBuffer, np.random.Generator]:
    rng = np.random.default_rng(0)
    buffer = ReplayBuffer(
        512, 3, 1, num_advisors=k, store_advice=not lea_v, store_next_advice=lea_v
    )
    for _ in range(512):
        rows = (rng.uniform(-2, 2, (k, 1)).astype(np.float32), np.ones(k, bool))
        buffer.add(
            rng.normal(size=3),
            rng.uniform(-2, 2, 1),
            float(rng.normal()),
            rng.normal(size=3),
            False,
            advice=rows,
            next_advice=rows,
        )
    return buffer, rng


def test_lea_v_target_uses_the_stored_next_state_advice():
    space = gym.make("Pendulum-v1").action_space
    torch.manual_seed(0)
    agent = LEAV(3, space, AgentConfig(hidden_sizes=(32, 32)))
    buffer, rng = _filled_buffer(3, lea_v=True)
    batch = buffer.sample(256, rng)
    next_obs = agent.tensor(batch.next_obs)
    with torch.no_grad():
        with_advice = agent.next_state_value(batch, next_obs)
        student_only = TD3.next_state_value(agent, batch, next_obs)
        # the target is the best candidate, so never below the student's own value ...
        assert torch.all(with_advice >= student_only - 1e-6)
        # ... and strictly above it where an advisor's action is better
        assert (with_advice > student_only + 1e-4).float().mean() > 0.2
        # changing the stored advice changes the target: it is really read
        batch.next_advice = batch.next_advice + 1.0
        assert not torch.allclose(agent.next_state_value(batch, next_obs), with_advice)
        # masked (invalid) advice is ignored
        batch.next_advice_valid[:] = False
        torch.testing.assert_close(agent.next_state_value(batch, next_obs), student_only)


def test_lea_p_imitation_loss_is_a_per_sample_squared_norm():
    space = gym.make("Hopper-v5").action_space
    torch.manual_seed(0)
    agent = LEAP(11, space, AgentConfig(hidden_sizes=(32, 32)), options=LEAPOptions(beta_a=1.0))
    rng = np.random.default_rng(1)
    buffer = ReplayBuffer(64, 11, 3, num_advisors=2, store_advice=True)
    for _ in range(64):
        buffer.add(
            rng.normal(size=11),
            rng.uniform(-1, 1, 3),
            0.0,
            rng.normal(size=11),
            False,
            advice=(rng.uniform(-1, 1, (2, 3)).astype(np.float32), np.ones(2, bool)),
        )
    batch = buffer.sample(32, rng)
    obs = agent.tensor(batch.obs)
    mu = agent.actor(obs)
    loss = agent.imitation_loss(batch, obs, mu)
    with torch.no_grad():
        candidates = torch.cat([agent.tensor(batch.advice), mu[:, None]], dim=1)
        values = agent.candidate_values(obs, candidates, "online")
        best = candidates[torch.arange(32), values.argmax(dim=1)]
        per_sample = ((mu - best) ** 2).sum(dim=1).mean()
        summed_then_squared = ((mu - best).sum(dim=0) ** 2).sum() / 32  # the authors' bug
    assert float(loss.detach()) == pytest.approx(float(per_sample), rel=1e-6)
    assert float(loss.detach()) != pytest.approx(float(summed_then_squared), rel=1e-2)


def _final_state(result_dir):
    rows = list(csv.DictReader((result_dir / "metrics.csv").open()))
    student = load_actor(result_dir / "student.safetensors")
    return rows, student.weights


def test_interrupted_and_resumed_run_ends_with_the_same_numbers(tmp_path):
    advisors = [CallableAdvisor(_swing_free_pd, name="pd")]
    extra = {"eval_every": 500, "eval_episodes": 2, "checkpoint_every": 600}
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        straight = Trainer(_pendulum_config(tmp_path / "a", "lea-v", 2000, **extra), advisors).run()
        config = _pendulum_config(tmp_path / "b", "lea-v", 2000, **extra)
        Trainer(config, advisors).run(
            stop_after_steps=1500
        )  # "crashes" 300 steps after a checkpoint
        resumed = Trainer(config, advisors).run()
    rows_a, weights_a = _final_state(straight.out_dir)
    rows_b, weights_b = _final_state(resumed.out_dir)
    assert [r["step"] for r in rows_b] == ["500", "1000", "1500", "2000"]
    for a, b in zip(rows_a, rows_b, strict=True):
        assert {k: v for k, v in a.items() if k != "steps_per_s"} == {
            k: v for k, v in b.items() if k != "steps_per_s"
        }
    for wa, wb in zip(weights_a, weights_b, strict=True):
        np.testing.assert_array_equal(wa, wb)


def test_an_older_checkpoint_resumes_and_one_of_another_run_is_refused(tmp_path):
    """A key added since a checkpoint was written takes the default it had then; a key that
    changes what the run computes, or one this version does not know, is refused."""
    from advice_gym.algorithms.common.checkpoint import load_checkpoint, save_checkpoint

    config = pendulum_config(tmp_path, "none", 1200, checkpoint_every=400)
    Trainer(config).run(stop_after_steps=1000)
    path = tmp_path / "checkpoint.pt"
    state = load_checkpoint(path)
    written_at = state["counters"]["step"]
    del state["config"]["agent"]["acting"]  # as written before ``agent.acting`` existed
    save_checkpoint(path, state)

    other = pendulum_config(tmp_path, "none", 1200, checkpoint_every=400, **{"agent.tau": 0.01})
    with pytest.raises(ValueError, match="written by a run with another configuration"):
        Trainer(other).run()
    state["config"]["agent"]["dropout"] = 0.1
    save_checkpoint(path, state)
    with pytest.raises(ValueError, match=r"cannot read \(agent.dropout: Extra inputs"):
        Trainer(config).run()
    del state["config"]["agent"]["dropout"]
    save_checkpoint(path, state)

    resumed = Trainer(config).run()
    assert 400 <= written_at < 1000 and resumed.steps == 1200
    rows = list(csv.DictReader((tmp_path / "metrics.csv").open()))
    assert [r["step"] for r in rows] == ["1200"]


def test_a_nan_loss_stops_the_run_and_keeps_the_last_checkpoint(tmp_path, monkeypatch):
    config = _pendulum_config(tmp_path, "none", 3000, **{"checkpoint_every": 400})
    trainer = Trainer(config)
    original = TD3.update
    calls = {"n": 0}

    def poisoned(self, batch):
        calls["n"] += 1
        if calls["n"] == 1500:
            batch.rewards[:] = np.nan
        return original(self, batch)

    monkeypatch.setattr(TD3, "update", poisoned)
    with pytest.raises(TrainingDivergedError, match="critic_loss became nan"):
        trainer.run()
    checkpoint = torch.load(tmp_path / "none" / "checkpoint.pt", weights_only=True)
    assert 0 < checkpoint["counters"]["step"] <= 2000
    for tensor in checkpoint["agent"]["actor"].values():
        assert torch.isfinite(tensor).all()


@pytest.mark.parametrize(
    ("overrides", "message"),
    [
        ({"agent.batch_size": 512, "agent.buffer_size": 100}, "larger than agent.buffer_size"),
        ({"advice.commitment": 0}, "advice.commitment"),
        ({"agent.learning_rate": 0.1}, "agent.learning_rate: unknown key"),
        ({"total_steps": "many"}, "total_steps"),
        ({"advice.method": "lea-q"}, "advice.method: unknown method 'lea-q'"),
        ({"advice.reuse_prob": 1.5}, "advice.reuse_prob"),
        ({"advice.method": "finetune"}, "advice.options.advisor: Field required"),
        ({"advice.method": "none", "advice.options.beta_a": 1}, "'none' takes no advice.options"),
    ],
)
def test_bad_configs_are_rejected_with_the_key_named(overrides, message):
    """The configuration checks its data; the method table checks the method and options."""
    with pytest.raises(ConfigError, match=message):
        resolve(load_config(overrides=overrides).advice)


def test_yaml_configs(tmp_path):
    good = tmp_path / "run.yaml"
    good.write_text("env_id: Pendulum-v1\nagent:\n  batch_size: 32\nadvice:\n  method: lea-p\n")
    config = load_config(good, {"seed": 3})
    assert (config.env_id, config.agent.batch_size, config.advice.method, config.seed) == (
        "Pendulum-v1",
        32,
        "lea-p",
        3,
    )
    bad = tmp_path / "bad.yaml"
    bad.write_text("agent: [1, 2\n")
    with pytest.raises(ConfigError, match=r"bad\.yaml is not valid YAML"):
        load_config(bad)
    typo = tmp_path / "typo.yaml"
    typo.write_text("agnet:\n  batch_size: 3\n")
    with pytest.raises(ConfigError, match=r"(?s)typo\.yaml.*agnet: unknown key"):
        load_config(typo)


def test_evaluation_uses_the_student_alone():
    env = gym.make("Pendulum-v1")
    agent = TD3(3, env.action_space, AgentConfig(hidden_sizes=(16,)))
    first = evaluate(agent, env, 2, seed=4)
    assert first == evaluate(agent, env, 2, seed=4)  # deterministic, seeded
    guided = GuidedEnv(gym.make("Pendulum-v1"), [CallableAdvisor(_swing_free_pd, name="pd")])
    assert evaluate(agent, guided, 2, seed=4) == first  # advisors never act in evaluation


class _Countdown(gym.Env):
    """Reward 1 at every step; terminates after ``length`` steps (``None``: never)."""

    observation_space = gym.spaces.Box(-1.0, 1.0, (1,), np.float32)
    action_space = gym.spaces.Box(-1.0, 1.0, (1,), np.float32)

    def __init__(self, length: int | None) -> None:
        self.length, self.t = length, 0

    def reset(self, *, seed=None, options=None):
        super().reset(seed=seed)
        self.t = 0
        return np.zeros(1, np.float32), {}

    def step(self, action):
        self.t += 1
        return np.zeros(1, np.float32), 1.0, self.t == self.length, False, {}


def _constant_critic(value: float) -> TD3:
    agent = TD3(1, _Countdown.action_space, AgentConfig(hidden_sizes=(4,)))
    last = agent.critic.q[0][-1]
    with torch.no_grad():
        last.weight.zero_()
        last.bias.fill_(value)
    return agent


def test_the_critic_check_compares_q_with_the_discounted_returns_that_followed():
    from advice_gym.algorithms import CriticCheck

    gamma = 0.9
    # terminated after 5 steps: every state counts, G_t = (1 - gamma^(5 - t)) / (1 - gamma)
    check = CriticCheck(gamma)
    evaluate(_constant_critic(2.5), _Countdown(5), episodes=2, seed=0, values=check)
    expected = np.mean([(1 - gamma ** (5 - t)) / (1 - gamma) for t in range(5)])
    assert check.critic == pytest.approx(2.5)
    assert check.actual == pytest.approx(expected)
    # cut by a time limit: only states at least `horizon` steps before the cut count
    assert check.horizon == 44  # 0.9 ** 44 < 0.01 <= 0.9 ** 43
    check = CriticCheck(gamma)
    limited = gym.wrappers.TimeLimit(_Countdown(None), max_episode_steps=100)
    evaluate(_constant_critic(7.0), limited, episodes=1, seed=0, values=check)
    expected = np.mean([(1 - gamma ** (100 - t)) / (1 - gamma) for t in range(100 - 44)])
    assert check.actual == pytest.approx(expected)
    assert 9.9 < check.actual < 10.0  # close to the infinite-horizon value 1 / (1 - gamma)
    # a cut episode shorter than the horizon says nothing
    short = CriticCheck(gamma)
    cut_early = gym.wrappers.TimeLimit(_Countdown(None), max_episode_steps=30)
    evaluate(_constant_critic(7.0), cut_early, episodes=1, seed=0, values=short)
    assert np.isnan(short.critic) and np.isnan(short.actual)


def test_every_evaluation_logs_the_critic_beside_the_returns_it_estimates(tmp_path):
    extra = {"agent.gamma": 0.9, "eval_every": 600, "eval_episodes": 2}
    Trainer(_pendulum_config(tmp_path, "none", steps=1200, **extra)).run()
    with open(tmp_path / "none" / "metrics.csv") as handle:
        rows = list(csv.DictReader(handle))
    assert len(rows) == 2 and all(np.isfinite(float(r["eval_value_critic"])) for r in rows)
    # Pendulum's rewards are at most 0, and its 200 steps leave 156 counted states per episode
    assert all(float(r["eval_value_actual"]) <= 0 for r in rows)
    # at gamma 0.99 no state of a 200-step episode counts: the cells stay empty
    Trainer(_pendulum_config(tmp_path / "b", "none", steps=600, eval_every=600)).run()
    with open(tmp_path / "b" / "none" / "metrics.csv") as handle:
        row = next(csv.DictReader(handle))
    assert "eval_value_critic" not in row and np.isfinite(float(row["eval_return"]))


def test_the_done_record_keeps_cpu_time_which_a_pause_does_not_add_to(tmp_path, monkeypatch):
    """The wall time counts a paused or crowded process; the CPU time, what training used."""
    evaluate = Trainer._evaluate

    def paused(self, *args, **kwargs):  # as a process stopped for 0.2 s at every evaluation
        time.sleep(0.2)
        return evaluate(self, *args, **kwargs)

    monkeypatch.setattr(Trainer, "_evaluate", paused)
    config = _pendulum_config(tmp_path, "none", 1000, eval_every=250, checkpoint_every=500)
    Trainer(config).run(stop_after_steps=600)
    first = torch.load(config.out_dir / "checkpoint.pt", weights_only=False)["counters"]
    resumed = Trainer(config).run()
    done = json.loads((config.out_dir / "done.json").read_text())
    assert done["cpu_seconds"] == resumed.cpu_seconds and done["cpu_seconds"] > first["cpu_s"] > 0
    # four evaluations slept 0.8 s in all: wall time only
    assert done["train_seconds"] - done["cpu_seconds"] >= 0.7


def test_a_stack_shares_its_cpu_time_among_its_seeds(tmp_path):
    from advice_gym.algorithms.stacked_trainer import StackedTrainer

    configs = [
        pendulum_config(tmp_path / f"s{seed}", "none", 600, seed=seed, eval_every=300)
        for seed in (0, 1)
    ]
    stack = StackedTrainer(configs)
    before = time.process_time()
    results = stack.run()
    used = time.process_time() - before
    shares = [r.cpu_seconds for r in results]
    assert shares[0] == pytest.approx(shares[1], abs=0.2)
    # the loop's CPU time, split, not counted twice (each share rounded to 0.1 s)
    assert 0.5 * used <= sum(shares) <= used + 0.1


def test_a_done_record_this_version_cannot_read_leaves_the_run_to_its_checkpoint(tmp_path):
    """An unreadable ``done.json`` is no finished run: the final checkpoint decides, and the run
    ends where it was with a done record written again."""
    config = _pendulum_config(tmp_path, "none", 600, eval_every=300, checkpoint_every=300)
    first = Trainer(config).run()
    done = config.out_dir / "done.json"
    done.write_text('{"steps": "six hundred"}')  # no total_steps: another version's record
    lines: list[str] = []
    again = Trainer(config).run(announce=lines.append)
    assert not again.already_complete and "resuming from the checkpoint" in lines[0]
    record = json.loads(done.read_text())
    assert record["total_steps"] == 600 and record["final_return"] == first.final_return
    assert list(record) == [
        "total_steps",
        "steps",
        "final_return",
        "best_return",
        "train_seconds",
        "cpu_seconds",
    ]
    assert Trainer(config).run().already_complete  # now it reads as finished


def test_the_final_checkpoint_holds_the_buffer_as_it_was_at_the_kept_boundary(tmp_path):
    from advice_gym.algorithms.common.checkpoint import EpisodeBoundary, load_checkpoint

    buffer = ReplayBuffer(5, 1, 1)
    for i in range(2):
        buffer.add(np.array([i]), np.array([0.0]), float(i), np.array([i + 1]), False)
    boundary = EpisodeBoundary()
    assert not boundary.save(tmp_path / "none.pt", buffer)  # nothing kept yet
    state = {"agent": {"w": torch.zeros(2)}, "counters": {"step": 2}}
    boundary.remember(state, len(buffer))
    state["agent"]["w"] += 1  # the learner goes on training; the kept copy does not
    buffer.add(np.array([2]), np.array([0.0]), 2.0, np.array([3]), False)
    assert boundary.save(tmp_path / "final.pt", buffer)
    written = load_checkpoint(tmp_path / "final.pt")
    assert written["counters"]["step"] == 2 and written["agent"]["w"].tolist() == [0.0, 0.0]
    assert written["buffer"]["size"] == 2  # the first 2 transitions only
    assert written["buffer"]["arrays"]["rewards"].tolist() == [0.0, 1.0]
    for i in range(3, 6):  # the buffer wraps around: the boundary's transitions are gone
        buffer.add(np.array([i]), np.array([0.0]), float(i), np.array([i + 1]), False)
    assert not boundary.save(tmp_path / "wrapped.pt", buffer)
    assert not (tmp_path / "wrapped.pt").exists()


def test_a_run_clock_counts_earlier_sittings_and_shares_cpu_among_a_stack():
    from advice_gym.algorithms.common.clock import RunClock

    clock = RunClock()
    clock.restore(wall_s=10.0, cpu_s=4.0)
    clock.start_sitting(sharing=4)
    start = time.process_time()
    while time.process_time() - start < 0.2:  # 0.2 CPU seconds of work
        pass
    used = time.process_time() - start
    assert 4.0 + used / 4 <= clock.cpu_s <= 4.0 + (used + 0.05) / 4
    assert clock.wall_s >= 10.0 + used * 0.9
    with pytest.raises(ValueError, match="sharing must be at least 1"):
        clock.start_sitting(sharing=0)


def test_a_checkpoint_goes_on_with_more_steps_and_fewer_only_while_unfinished(tmp_path):
    from advice_gym.algorithms.resume import ConfigMismatchError, check_resumable

    def config(steps, out_dir=tmp_path, **overrides):
        return pendulum_config(out_dir, "none", steps, eval_every=500, **overrides)

    written = config(1000).model_dump(mode="json")
    where = tmp_path / "checkpoint.pt"
    longer = config(5000, tmp_path / "elsewhere")  # out_dir only presents
    check_resumable(written, longer, where, step=800)
    check_resumable(written, config(900), where, step=800)
    with pytest.raises(ConfigMismatchError, match=r"total_steps \(1000 there, 700 now\)") as err:
        check_resumable(written, config(700), where, step=800)
    assert err.value.keys == ["total_steps"] and str(where) in str(err.value)
    other = config(1000, **{"agent.gamma": 0.9, "seed": 3})
    with pytest.raises(ConfigMismatchError) as err:
        check_resumable(written, other, where, step=800)
    assert err.value.keys == ["agent.gamma", "seed"]
