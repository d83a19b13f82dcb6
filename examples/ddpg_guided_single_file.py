"""DDPG with advice in one file: your own training loop on a GuidedEnv.

A reference for bringing your own agent. It uses nothing from advice-gym's trainer: only
``GuidedEnv`` (the advice in ``info["advice"]``, ``commit`` to follow an advisor) and the zoo's
advisors. The loop is DDPG (Lillicrap et al. 2016) in the style of CleanRL's
``ddpg_continuous_action.py``; the advice enters in two places, marked ADVICE:

1. acting: with probability ``--reuse-prob``, when no commitment is running, the critic scores
   each advisor's advice and the actor's own action, ``Q(s, a)``, and the env commits to the
   advisor that wins for ``--commitment`` steps (LEA's eq. 5);
2. storing: the replay buffer holds ``info["executed_action"]``, the action that really ran.

Run it with ``python examples/ddpg_guided_single_file.py --total-steps 50000``.
"""

from __future__ import annotations

import argparse
import time

import gymnasium as gym
import numpy as np
import torch
from torch import nn

from advice_gym import GuidedEnv
from advice_gym.zoo import load_zoo


def parse_args(argv: list[str] | None = None) -> argparse.Namespace:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--env-id", default="Hopper-v5")
    parser.add_argument("--advisors", default="td3-Hopper*", help="zoo pattern")
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--total-steps", type=int, default=50_000)
    parser.add_argument("--learning-starts", type=int, default=1000)
    parser.add_argument("--buffer-size", type=int, default=1_000_000)
    parser.add_argument("--batch-size", type=int, default=256)
    parser.add_argument("--learning-rate", type=float, default=3e-4)
    parser.add_argument("--gamma", type=float, default=0.99)
    parser.add_argument("--tau", type=float, default=0.005)
    parser.add_argument("--exploration-noise", type=float, default=0.1)
    parser.add_argument("--reuse-prob", type=float, default=0.2)
    parser.add_argument("--commitment", type=int, default=5)
    parser.add_argument("--log-every", type=int, default=5000)
    return parser.parse_args(argv)


class QNetwork(nn.Module):
    def __init__(self, obs_size: int, act_size: int) -> None:
        super().__init__()
        self.net = nn.Sequential(
            nn.Linear(obs_size + act_size, 256), nn.ReLU(), nn.Linear(256, 256), nn.ReLU(),
            nn.Linear(256, 1),
        )  # fmt: skip

    def forward(self, obs: torch.Tensor, act: torch.Tensor) -> torch.Tensor:
        return self.net(torch.cat([obs, act], dim=-1))


class Actor(nn.Module):
    def __init__(self, obs_size: int, low: np.ndarray, high: np.ndarray) -> None:
        super().__init__()
        self.net = nn.Sequential(
            nn.Linear(obs_size, 256), nn.ReLU(), nn.Linear(256, 256), nn.ReLU(),
            nn.Linear(256, len(low)), nn.Tanh(),
        )  # fmt: skip
        self.register_buffer("scale", torch.as_tensor((high - low) / 2.0, dtype=torch.float32))
        self.register_buffer("bias", torch.as_tensor((high + low) / 2.0, dtype=torch.float32))

    def forward(self, obs: torch.Tensor) -> torch.Tensor:
        return self.net(obs) * self.scale + self.bias


def train(args: argparse.Namespace) -> dict[str, int]:
    """Train; return how many steps each advisor and the agent acted."""
    rng = np.random.default_rng(args.seed)
    torch.manual_seed(args.seed)
    torch.set_num_threads(1)

    env = GuidedEnv(gym.make(args.env_id), load_zoo(args.advisors), commitment=args.commitment)
    assert isinstance(env.action_space, gym.spaces.Box), "DDPG needs continuous actions"
    low, high = env.action_space.low, env.action_space.high
    obs_size, act_size = int(np.prod(env.observation_space.shape or ())), len(low)
    actor, qf = Actor(obs_size, low, high), QNetwork(obs_size, act_size)
    target_actor, qf_target = Actor(obs_size, low, high), QNetwork(obs_size, act_size)
    target_actor.load_state_dict(actor.state_dict())
    qf_target.load_state_dict(qf.state_dict())
    q_optimizer = torch.optim.Adam(qf.parameters(), lr=args.learning_rate)
    actor_optimizer = torch.optim.Adam(actor.parameters(), lr=args.learning_rate)

    size = min(args.buffer_size, args.total_steps)
    buffer = {
        "obs": np.zeros((size, obs_size), np.float32),
        "action": np.zeros((size, act_size), np.float32),
        "reward": np.zeros(size, np.float32),
        "next_obs": np.zeros((size, obs_size), np.float32),
        "terminated": np.zeros(size, np.float32),
    }
    episode_return, returns, start = 0.0, [], time.time()
    obs, info = env.reset(seed=args.seed)
    for step in range(args.total_steps):
        if step < args.learning_starts:
            action = env.action_space.sample()
        else:
            with torch.no_grad():
                action = actor(torch.as_tensor(obs, dtype=torch.float32)).numpy()
            action += rng.normal(0.0, args.exploration_noise * (high - low) / 2.0)
            action = np.clip(action, low, high).astype(np.float32)
            # ADVICE 1: score the advice and our own action with the critic; follow the best
            if env.commitment_left == 0 and rng.random() < args.reuse_prob:
                candidates = np.concatenate([info["advice"], action[None]])
                with torch.no_grad():
                    obs_t = torch.as_tensor(obs, dtype=torch.float32).expand(len(candidates), -1)
                    scores = qf(obs_t, torch.as_tensor(candidates)).squeeze(-1).numpy()
                scores[:-1][~info["advice_valid"]] = -np.inf
                best = int(scores.argmax())
                if best < len(info["advice"]):
                    env.commit(best)

        next_obs, reward, terminated, truncated, info = env.step(action)
        # ADVICE 2: store what was executed (an advisor's action while committed)
        i = step % size
        buffer["obs"][i], buffer["action"][i] = obs, info["executed_action"]
        buffer["reward"][i], buffer["next_obs"][i] = float(reward), next_obs
        buffer["terminated"][i] = float(terminated)  # a truncation still bootstraps
        episode_return += float(reward)
        obs = next_obs
        if terminated or truncated:
            returns.append(episode_return)
            episode_return = 0.0
            obs, info = env.reset()

        if step >= args.learning_starts:
            idx = rng.integers(0, min(step + 1, size), args.batch_size)
            b = {k: torch.as_tensor(v[idx]) for k, v in buffer.items()}
            with torch.no_grad():
                next_q = qf_target(b["next_obs"], target_actor(b["next_obs"])).squeeze(-1)
                target = b["reward"] + args.gamma * (1.0 - b["terminated"]) * next_q
            q_loss = nn.functional.mse_loss(qf(b["obs"], b["action"]).squeeze(-1), target)
            q_optimizer.zero_grad()
            q_loss.backward()
            q_optimizer.step()

            actor_loss = -qf(b["obs"], actor(b["obs"])).mean()
            actor_optimizer.zero_grad()
            actor_loss.backward()
            actor_optimizer.step()
            with torch.no_grad():
                for net, target_net in ((actor, target_actor), (qf, qf_target)):
                    for p, tp in zip(net.parameters(), target_net.parameters(), strict=True):
                        tp.mul_(1.0 - args.tau).add_(args.tau * p)

        if (step + 1) % args.log_every == 0:
            counts = env.follow_counts()
            advised = sum(v for k, v in counts.items() if k != "agent") / (step + 1)
            recent = np.mean(returns[-10:]) if returns else float("nan")
            print(
                f"step {step + 1}: return (last 10 episodes) {recent:.1f}, "
                f"advisors acted {advised:.1%}, {(step + 1) / (time.time() - start):.0f} steps/s"
            )
    return env.follow_counts()


def main(argv: list[str] | None = None) -> None:
    print("who acted:", train(parse_args(argv)))


if __name__ == "__main__":
    main()
