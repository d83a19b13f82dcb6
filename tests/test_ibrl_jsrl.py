"""IBRL, JSRL and the ensemble critic, against hand computations on small batches."""

from __future__ import annotations

import csv

import gymnasium as gym
import numpy as np
import pytest
from pydantic import ValidationError

torch = pytest.importorskip("torch")

from advice_gym import CallableAdvisor, GuidedEnv  # noqa: E402
from advice_gym.algorithms import TD3, AgentConfig, Trainer, load_config  # noqa: E402
from advice_gym.algorithms.common.buffer import Batch  # noqa: E402
from advice_gym.algorithms.evaluation import episode_seed  # noqa: E402
from advice_gym.algorithms.ibrl import IBRL, IBRLOptions, ibrl_act, soft_choice  # noqa: E402
from advice_gym.algorithms.jsrl import JSRL, JSRLOptions  # noqa: E402

PENDULUM = gym.make("Pendulum-v1")


@pytest.fixture(autouse=True)
def _seeded_torch() -> None:
    """Every test builds its networks from the same stream, whatever ran before it."""
    torch.manual_seed(123)


def _batch(rng: np.random.Generator, n: int = 8, k: int = 2) -> Batch:
    return Batch(
        obs=rng.normal(size=(n, 3)).astype(np.float32),
        actions=rng.uniform(-2, 2, (n, 1)).astype(np.float32),
        rewards=rng.normal(size=n).astype(np.float32),
        next_obs=rng.normal(size=(n, 3)).astype(np.float32),
        terminated=np.zeros(n, np.float32),
        advice=None,
        advice_valid=None,
        next_advice=rng.uniform(-2, 2, (n, k, 1)).astype(np.float32),
        next_advice_valid=np.ones((n, k), bool),
    )


def test_the_target_is_the_minimum_over_the_drawn_members():
    config = AgentConfig(algorithm="td3", hidden_sizes=(16,), n_critics=5, target_critics=2)
    torch.manual_seed(6)
    agent = TD3(3, PENDULUM.action_space, config)
    torch.manual_seed(0)
    agent.draw_target_members()
    members = agent._members
    assert len(members) == 2 and members == sorted(set(members))
    next_obs = torch.randn(6, 3)
    torch.manual_seed(1)
    got = agent.next_state_value(_batch(np.random.default_rng(0)), next_obs)
    torch.manual_seed(1)  # the same target smoothing noise
    action = agent.target_action(next_obs)
    every = agent.critic_target(next_obs, action)  # (5, 6)
    by_hand = torch.minimum(every[members[0]], every[members[1]])
    torch.testing.assert_close(got, by_hand)
    assert (got >= every.min(dim=0).values).all()  # a subset's minimum is never lower


def test_layer_norm_and_the_actor_ascending_the_minimum():
    config = AgentConfig(hidden_sizes=(16,), n_critics=3, critic_layer_norm=True, actor_q="min")
    agent = TD3(3, PENDULUM.action_space, config)
    assert any(isinstance(m, torch.nn.LayerNorm) for m in agent.critic.q[0])
    obs = torch.randn(4, 3)
    action = agent.actor(obs)
    torch.testing.assert_close(
        agent.policy_value(obs, action), agent.critic(obs, action).min(dim=0).values
    )


def test_ibrl_target_is_the_best_candidate_under_the_pessimistic_critic():
    agent = IBRL(
        3,
        PENDULUM.action_space,
        AgentConfig(algorithm="td3", hidden_sizes=(16,)),
        options=IBRLOptions(),
    )
    assert agent.config.n_critics == 5 and agent.config.target_critics == 2
    batch = _batch(np.random.default_rng(1))
    next_obs = torch.as_tensor(batch.next_obs)
    torch.manual_seed(2)
    agent.draw_target_members()
    members = list(agent._members)
    torch.manual_seed(3)
    got = agent.next_state_value(batch, next_obs)
    torch.manual_seed(3)
    student = agent.target_action(next_obs)
    candidates = [torch.as_tensor(batch.next_advice[:, i]) for i in range(2)] + [student]
    values = torch.stack(
        [agent.critic_target(next_obs, c)[members].min(dim=0).values for c in candidates], dim=1
    )
    torch.testing.assert_close(got, values.max(dim=1).values)


def test_soft_choice_follows_softmax():
    values = torch.tensor([[0.0, 1.0, -torch.inf]]).repeat(4000, 1)
    drawn = soft_choice(values, beta=1.0, generator=torch.Generator().manual_seed(0))
    share = float((drawn == 1).float().mean())
    assert abs(share - np.exp(1) / (1 + np.exp(1))) < 0.03  # 0.731
    assert not (drawn == 2).any()  # -inf is never drawn
    sharp = soft_choice(values[:10], beta=1e4)
    assert (sharp == 1).all()


@pytest.mark.parametrize("advice", [2.0, -2.0])
def test_ibrl_acts_with_the_advisor_for_one_step_when_the_critic_prefers_it(advice):
    advisor = CallableAdvisor(lambda obs: np.full((len(obs), 1), advice), name="push")
    env = GuidedEnv(gym.make("Pendulum-v1"), [advisor], random_advisor=False)
    options = IBRLOptions(layer_norm=False)
    agent = IBRL(3, env.action_space, AgentConfig(hidden_sizes=(16,)), options=options)
    with torch.no_grad():  # Q(s, a) = 10 (a + 5): the larger action is worth more
        for q in agent.critic_target.q:
            for param in q.parameters():
                param.zero_()
            q[0].weight[0, 3] = 1.0  # the action input
            q[0].bias[0] = 5.0  # stays positive through the ReLU
            q[-1].weight[0, 0] = 10.0
    obs, info = env.reset(seed=0)
    rng = np.random.default_rng(0)
    action = ibrl_act(agent, obs, info, env, rng, load_config().advice)
    _, _, _, _, info = env.step(action)
    if advice > 0:  # +2 is the largest action: the advisor's wins, for one step
        assert int(info["acted_by"]) == 0 and float(info["executed_action"][0]) == 2.0
    else:  # -2 is the smallest: the student's own noisy action wins
        assert int(info["acted_by"]) == -1 and float(info["executed_action"][0]) > -2.0
    assert env.committed_advisor is None  # one step only


def _short_run(
    out_dir, method: str, steps: int, eval_every: int, eval_episodes: int, *, warmup: int, **more
):
    """A short Pendulum-v1 run of ``method``: 16-unit networks, batches of 32."""
    return load_config(
        overrides={
            "env_id": "Pendulum-v1",
            "advice.method": method,
            "agent.hidden_sizes": [16],
            "agent.batch_size": 32,
            "agent.warmup_steps": warmup,
            "total_steps": steps,
            "eval_every": eval_every,
            "eval_episodes": eval_episodes,
            "out_dir": str(out_dir),
            "progress": False,
            "tensorboard": False,
            **more,
        }
    )


def test_commit_for_a_number_of_steps():
    advisor = CallableAdvisor(lambda obs: np.zeros((len(obs), 1)), name="zero")
    env = GuidedEnv(gym.make("Pendulum-v1"), [advisor], commitment=5)
    env.reset(seed=0)
    env.commit("zero", steps=3)
    acted = [int(env.step(env.action_space.sample())[4]["acted_by"]) for _ in range(5)]
    assert acted == [0, 0, 0, -1, -1]
    with pytest.raises(ValueError, match="steps must be an integer >= 1"):
        env.commit(0, steps=0)


def test_jsrl_hands_the_first_h_steps_of_each_episode_to_the_guide(tmp_path):
    guide = CallableAdvisor(lambda obs: np.full((len(obs), 1), 1.5), name="guide")
    options = {"max_horizon": 40, "stages": 4}
    config = _short_run(tmp_path, "jsrl", 400, 400, 1, warmup=0, **{"advice.options": options})
    trainer = Trainer(config, [guide])
    assert trainer.names == ["guide"]  # no random advisor beside the guide
    trainer.run()
    (row,) = csv.DictReader((tmp_path / "metrics.csv").open())
    assert float(row["acted_guide"]) == pytest.approx(80 / 400)  # 40 steps of each 200-step episode
    assert float(row["jsrl_horizon"]) == 40.0  # the first evaluation sets the best, no step yet
    stored = trainer.buffer.actions[: trainer.buffer.size]
    assert np.all(stored[:40] == 1.5) and np.all(stored[200:240] == 1.5)  # the guide's, stored


@pytest.mark.parametrize("judge", ["student", "combined"])
def test_jsrl_scores_the_combined_policy_and_its_judge_moves_the_curriculum(tmp_path, judge):
    guide = CallableAdvisor(lambda obs: np.full((len(obs), 1), 1.5), name="guide")
    options = {"max_horizon": 40, "stages": 4, "judge": judge, "tolerance": 0.1}
    config = _short_run(tmp_path, "jsrl", 1600, 200, 2, warmup=0, **{"advice.options": options})
    Trainer(config, [guide]).run()
    rows = list(csv.DictReader((tmp_path / "metrics.csv").open()))
    # the combined policy: the guide for the first h steps of each 200-step episode, where h is
    # the horizon in force at that evaluation (the one the row before logged)
    horizons = [40.0] + [float(r["jsrl_horizon"]) for r in rows[:-1]]
    shares = [float(r["eval_guided_advice_share"]) for r in rows]
    assert shares == pytest.approx([h / 200 for h in horizons])
    # the curriculum, replayed by hand: it follows the judged returns and not the others
    logged = [float(r["jsrl_horizon"]) for r in rows]
    judged, other = "eval_return", "eval_return_guided"
    if judge == "combined":
        judged, other = other, judged
    assert logged == _curriculum([float(r[judged]) for r in rows], 40, 4, 0.1)
    assert logged != _curriculum([float(r[other]) for r in rows], 40, 4, 0.1)


@pytest.mark.parametrize(
    ("strategy", "measure"),
    [("curriculum", "guide"), ("random", "guide"), ("curriculum", "guide-mean")],
)
def test_jsrl_from_the_guides_episode_length_measures_it_at_the_first_evaluation(
    tmp_path, strategy, measure
):
    # a guide that makes Hopper-v5 fall within about 22 steps: with the time limit (1000) as
    # the largest h the student would never act; with max_horizon "guide" h starts at the
    # longest of the guide's episodes at the first evaluation
    guide = CallableAdvisor(lambda obs: np.full((len(obs), 3), 1.0), name="guide")
    options = {"max_horizon": measure, "stages": 4, "strategy": strategy}
    more = {"advice.options": options, "env_id": "Hopper-v5"}
    config = _short_run(tmp_path, "jsrl", 600, 300, 2, warmup=0, **more)
    trainer = Trainer(config, [guide])
    trainer.run()
    first, second = list(csv.DictReader((tmp_path / "metrics.csv").open()))
    env = gym.make("Hopper-v5")
    lengths = []  # the guide alone from the first evaluation's start states, by hand
    for episode in range(2):
        env.reset(seed=episode_seed(episode_seed(0, 10**6), episode))
        steps, done = 0, False
        while not done:
            _, _, terminated, truncated, _ = env.step(np.full(3, 1.0))
            steps, done = steps + 1, terminated or truncated
        lengths.append(steps)
    assert 15 < max(lengths) < 30
    largest = max(lengths) if measure == "guide" else round(sum(lengths) / len(lengths))
    assert float(first["acted_guide"]) == 1.0  # whole episodes until the guide is measured
    assert float(first["eval_guided_advice_share"]) == 1.0  # the guide alone
    assert float(first["jsrl_horizon"]) == largest
    assert trainer.agent.horizons == [round(largest * (4 - i) / 4) for i in range(5)]
    if strategy == "random":  # h below the guide's length: the student acts after h steps
        assert 0.0 < float(second["acted_student"]) < 1.0
    restored = JSRL(11, env.action_space, AgentConfig(hidden_sizes=(16,)), options=JSRLOptions())
    restored.load_state_dict(trainer.agent.state_dict())
    assert (restored.max_horizon, restored.guide_measured) == (largest, True)


def test_jsrl_max_horizon_is_steps_or_guide():
    assert JSRLOptions(max_horizon="guide").max_horizon == "guide"
    assert JSRLOptions(max_horizon="guide-mean").max_horizon == "guide-mean"
    for bad in (0, "guides"):
        with pytest.raises(ValidationError):
            JSRLOptions(max_horizon=bad)
    agent = JSRL(
        3,
        PENDULUM.action_space,
        AgentConfig(hidden_sizes=(8,)),
        options=JSRLOptions(max_horizon="guide"),
    )
    with pytest.raises(ValueError, match="needs the guided policy's episode lengths"):
        agent.after_evaluation(-500.0, -400.0)


def _curriculum(returns: list[float], largest: int, stages: int, tolerance: float) -> list[float]:
    """JSRL's horizons after each evaluation, by hand."""
    best, stage, horizons = -np.inf, 0, []
    for value in returns:
        if best == -np.inf:
            best = value
        elif value >= best - tolerance * abs(best):
            stage = min(stage + 1, stages)
        best = max(best, value)
        horizons.append(largest * (stages - stage) / stages)
    return horizons


def test_jsrl_judged_on_the_combined_policy_needs_its_return():
    agent = JSRL(
        3,
        PENDULUM.action_space,
        AgentConfig(hidden_sizes=(8,)),
        options=JSRLOptions(max_horizon=100, judge="combined"),
    )
    with pytest.raises(ValueError, match="needs the combined policy's return"):
        agent.after_evaluation(-500.0)


def test_jsrl_random_horizons_and_its_state_in_checkpoints():
    options = JSRLOptions(strategy="random", max_horizon=50)
    agent = JSRL(3, PENDULUM.action_space, AgentConfig(hidden_sizes=(8,)), options=options)
    rng = np.random.default_rng(0)
    drawn = {agent.episode_horizon(None, rng) for _ in range(200)}
    assert min(drawn) >= 0 and max(drawn) < 50 and len(drawn) > 20
    curriculum = JSRL(
        3,
        PENDULUM.action_space,
        AgentConfig(hidden_sizes=(8,)),
        options=JSRLOptions(max_horizon=100, stages=2),
    )
    for ret in (-500, -400, -300):
        curriculum.after_evaluation(ret)
    assert curriculum.horizon == 0
    restored = JSRL(
        3,
        PENDULUM.action_space,
        AgentConfig(hidden_sizes=(8,)),
        options=JSRLOptions(max_horizon=100, stages=2),
    )
    restored.load_state_dict(curriculum.state_dict())
    assert (restored.stage, restored.best, restored.horizon) == (2, -300.0, 0)


def test_lea_v_soft_selection_draws_from_softmax_of_the_values():
    from advice_gym.algorithms.lea import LEAV, LEAVOptions, mask_invalid, soft_choice

    config = AgentConfig(algorithm="td3", hidden_sizes=(16,))
    agent = LEAV(3, PENDULUM.action_space, config, options=LEAVOptions(temperature=0.5))
    batch = _batch(np.random.default_rng(4), n=64)
    next_obs = torch.as_tensor(batch.next_obs)
    torch.manual_seed(5)
    got = agent.next_state_value(batch, next_obs)
    torch.manual_seed(5)  # the same smoothing noise, then the same draw
    student = agent.target_action(next_obs)
    candidates = torch.cat([torch.as_tensor(batch.next_advice), student[:, None, :]], dim=1)
    values = agent.candidate_values(next_obs, candidates, "target", twin_min=True)
    values = mask_invalid(values, torch.as_tensor(batch.next_advice_valid))
    chosen = soft_choice(values, beta=2.0)  # 1 / temperature
    torch.testing.assert_close(got, values[torch.arange(64), chosen])
    assert (got <= values.max(dim=1).values).all()
    hard = LEAV(3, PENDULUM.action_space, config)  # the paper's rule: the best candidate
    hard.critic_target.load_state_dict(agent.critic_target.state_dict())
    hard.actor_target.load_state_dict(agent.actor_target.state_dict())
    torch.manual_seed(5)
    torch.testing.assert_close(hard.next_state_value(batch, next_obs), values.max(dim=1).values)


@pytest.mark.parametrize("method", ["lea-v", "ibrl"])
def test_evaluations_score_the_guided_policy_beside_the_student(tmp_path, method):
    push = CallableAdvisor(lambda obs: np.full((len(obs), 1), 2.0), name="push")
    config = _short_run(tmp_path, method, 400, 200, 1, warmup=100)
    Trainer(config, [push]).run()
    rows = list(csv.DictReader((tmp_path / "metrics.csv").open()))
    assert len(rows) == 2
    for row in rows:
        assert float(row["eval_return_guided"]) < 0  # Pendulum's returns are negative
        assert 0.0 <= float(row["eval_guided_advice_share"]) <= 1.0


def test_lea_v_uniform_acting_choice_draws_candidates_alike_and_never_asks_the_critic():
    from advice_gym.algorithms.common.config import AdviceConfig
    from advice_gym.algorithms.lea import LEAV, LEAVOptions, lea_act

    push = CallableAdvisor(lambda obs: np.full((len(obs), 1), 2.0), name="push")
    pull = CallableAdvisor(lambda obs: np.full((len(obs), 1), -2.0), name="pull")
    guided = GuidedEnv(gym.make("Pendulum-v1"), [push, pull])  # + the random advisor
    options = LEAVOptions(acting_choice="uniform")
    agent = LEAV(3, PENDULUM.action_space, AgentConfig(hidden_sizes=(8,)), options=options)

    def no_critic(*args, **kwargs):
        raise AssertionError("the uniform choice consulted the critic")

    agent.first_critic_values = no_critic  # type: ignore[method-assign]
    advice = AdviceConfig(reuse_prob=1.0, commitment=1)
    rng = np.random.default_rng(0)
    obs, info = guided.reset(seed=0)
    counts = np.zeros(4)
    for _ in range(4000):
        lea_act(agent, obs, info, guided, rng, advice)
        counts[guided.committed_advisor if guided.committed_advisor is not None else 3] += 1
        guided.cancel_commitment()
    assert np.allclose(counts / counts.sum(), 0.25, atol=0.03)  # push, pull, random, student
    info = {**info, "advice_valid": np.array([True, False, True])}  # pull masked: never drawn
    drawn = set()
    for _ in range(300):
        lea_act(agent, obs, info, guided, rng, advice)
        drawn.add(guided.committed_advisor)
        guided.cancel_commitment()
    assert drawn == {0, 2, None}
