"""Our TD3/DDPG update against Stable-Baselines3's: the same weights and batches give the same
networks after several updates, so any difference in learning comes from elsewhere."""

from __future__ import annotations

import gymnasium as gym
import numpy as np
import pytest

torch = pytest.importorskip("torch")
sb3 = pytest.importorskip("stable_baselines3")

from stable_baselines3.common.logger import configure  # noqa: E402
from stable_baselines3.common.type_aliases import ReplayBufferSamples  # noqa: E402

from advice_gym.algorithms import TD3, AgentConfig  # noqa: E402
from advice_gym.algorithms.common.buffer import Batch  # noqa: E402

HIDDEN = (32, 32)


def _linears(module):
    return [m for m in module.modules() if isinstance(m, torch.nn.Linear)]


def _copy(source, target):
    with torch.no_grad():
        for a, b in zip(_linears(source), _linears(target), strict=True):
            b.weight.copy_(a.weight)
            b.bias.copy_(a.bias)


def _batches(n, size, rng):
    out = []
    for _ in range(n):
        out.append(
            Batch(
                obs=rng.normal(size=(size, 11)).astype(np.float32),
                actions=rng.uniform(-1, 1, (size, 3)).astype(np.float32),
                rewards=rng.normal(size=size).astype(np.float32),
                next_obs=rng.normal(size=(size, 11)).astype(np.float32),
                terminated=(rng.random(size) < 0.1).astype(np.float32),
                advice=None,
                advice_valid=None,
                next_advice=None,
                next_advice_valid=None,
            )
        )
    return out


@pytest.mark.parametrize("algorithm", ["ddpg", "td3"])
def test_one_update_equals_stable_baselines3(algorithm):
    """Hopper's actions are in [-1, 1], where SB3's scaled actions are the env's own."""
    td3 = algorithm == "td3"
    env = gym.make("Hopper-v5")
    model = sb3.TD3(
        "MlpPolicy",
        env,
        learning_rate=3e-4,
        batch_size=64,
        tau=0.005,
        gamma=0.99,
        policy_delay=2 if td3 else 1,
        target_policy_noise=0.2 if td3 else 0.0,
        target_noise_clip=0.5,
        policy_kwargs={"net_arch": list(HIDDEN), "n_critics": 2 if td3 else 1},
        seed=0,
        device="cpu",
    )
    ours = TD3(11, env.action_space, AgentConfig(algorithm=algorithm, hidden_sizes=HIDDEN))
    _copy(model.actor.mu, ours.actor.net)
    _copy(model.actor_target.mu, ours.actor_target.net)
    _copy(model.critic, ours.critic)
    _copy(model.critic_target, ours.critic_target)

    batches = _batches(6, 64, np.random.default_rng(0))
    samples = iter(
        ReplayBufferSamples(
            observations=torch.as_tensor(b.obs),
            actions=torch.as_tensor(b.actions),
            next_observations=torch.as_tensor(b.next_obs),
            dones=torch.as_tensor(b.terminated)[:, None],
            rewards=torch.as_tensor(b.rewards)[:, None],
        )
        for b in batches
    )
    model.replay_buffer.sample = lambda *args, **kwargs: next(samples)
    model.set_logger(configure(None, [""]))
    torch.manual_seed(1)
    model.train(gradient_steps=len(batches), batch_size=64)
    torch.manual_seed(1)  # the same target-smoothing draws, in the same order
    for batch in batches:
        ours.update(batch)

    for theirs, mine in (
        (model.actor.mu, ours.actor.net),
        (model.actor_target.mu, ours.actor_target.net),
        (model.critic, ours.critic),
        (model.critic_target, ours.critic_target),
    ):
        for a, b in zip(_linears(theirs), _linears(mine), strict=True):
            torch.testing.assert_close(b.weight, a.weight, rtol=0, atol=1e-6)
            torch.testing.assert_close(b.bias, a.bias, rtol=0, atol=1e-6)
    assert model._n_updates == ours.updates == len(batches)


def test_time_limits_bootstrap_and_terminations_do_not_as_in_stable_baselines3(tmp_path):
    """SB3 stores ``done * (1 - timeout)``: a truncated step bootstraps, a terminal one does
    not, and the stored next observation is the episode's last, not the reset's."""
    from advice_gym.algorithms import Trainer, load_config

    config = load_config(
        overrides={
            "env_id": "Hopper-v5",
            "env_kwargs": {"max_episode_steps": 30},
            "advice.method": "none",
            "total_steps": 400,
            "eval_every": 400,
            "eval_episodes": 1,
            "agent.warmup_steps": 400,  # random actions: Hopper falls, or hits the limit
            "agent.hidden_sizes": [16],
            "out_dir": str(tmp_path),
            "progress": False,
            "tensorboard": False,
        }
    )
    trainer = Trainer(config, [])
    trainer.run()
    buffer = trainer.buffer
    ends = np.flatnonzero(np.any(buffer.next_obs[:399] != buffer.obs[1:400], axis=1))
    assert len(ends) > 3  # episode ends: the next stored step starts from a reset
    terminal = buffer.terminated[ends] == 1.0
    assert terminal.any() and not terminal.all()  # both kinds of episode end occurred
    lengths = np.diff(np.concatenate([[-1], ends]))
    assert np.all(lengths[~terminal] == 30)  # the truncations: at the time limit
    assert np.all(lengths[terminal] < 30)
    assert buffer.terminated[:400].sum() == terminal.sum()  # nothing else is terminal


def test_acting_without_module_calls_gives_the_same_numbers():
    """The acting path skips torch's module machinery; its numbers must not change."""
    from advice_gym.algorithms.common.networks import Actor, Critic

    torch.manual_seed(0)
    env = gym.make("Hopper-v5")
    actor, critic = Actor(11, env.action_space, (64, 64)), Critic(11, 3, (64, 64), n=2)
    for rows in (1, 7):
        obs, act = torch.randn(rows, 11), torch.rand(rows, 3) * 2 - 1
        with torch.no_grad():
            assert torch.equal(actor.act(obs), actor(obs))
            assert torch.equal(critic.values(obs, act), critic(obs, act))
    assert actor.act(obs).grad_fn is None


def test_one_state_selection_picks_what_the_batched_selection_picks():
    from advice_gym.algorithms.lea import best_candidates, select_advice

    torch.manual_seed(0)
    agent = TD3(11, gym.make("Hopper-v5").action_space, AgentConfig(algorithm="td3"))
    rng = np.random.default_rng(0)
    picked = set()
    for _ in range(200):
        obs, student = rng.normal(size=11), rng.uniform(-1, 1, 3)
        advice, valid = rng.uniform(-1, 1, (4, 3)), rng.random(4) < 0.7
        for which in ("online", "target"):
            index, _ = best_candidates(
                agent,
                agent.tensor(obs)[None],
                agent.tensor(advice)[None],
                torch.as_tensor(valid)[None],
                agent.tensor(student)[None],
                which,
            )
            chosen = select_advice(agent, obs, advice, valid, student, which)
            assert chosen == int(index[0])
            assert chosen == 4 or valid[chosen]  # never a masked advisor
            picked.add(chosen)
    assert len(picked) == 5  # every candidate wins somewhere
