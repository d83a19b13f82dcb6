"""Bring your own agent: a UCB bandit that picks which advisor to commit to on Hopper-v5.

The agent knows nothing about Hopper. Whenever no commitment is running it either acts itself
(small random torques) or commits to one advisor for ``C`` steps, choosing with UCB1 on the
mean reward per step each choice earned so far. The point is the interface: the advice comes
in ``info["advice"]``, commitment is one call, and the wrapper reports who acted.

Run: ``python examples/bandit_over_advisors.py --episodes 20 --seed 0``
"""

from __future__ import annotations

import argparse
import math
import sys
from pathlib import Path

import gymnasium as gym
import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))

from hopper_controllers import hopper_controllers

from advice_gym import AGENT, GuidedEnv


def run(episodes: int, seed: int, commitment: int) -> dict[str, object]:
    """Run the bandit agent and return the episode returns and follow counts."""
    env = GuidedEnv(gym.make("Hopper-v5"), hopper_controllers(), commitment=commitment)
    arms = [*env.advisor_names, "agent"]
    totals = np.zeros(len(arms))  # reward earned while each arm acted
    steps = np.zeros(len(arms))
    rng = np.random.default_rng(seed)
    returns: list[float] = []
    env.reset(seed=seed)
    for _ in range(episodes):
        episode_return, done = 0.0, False
        while not done:
            if env.committed_advisor is None:
                arm = _ucb(totals, steps)
                if arms[arm] != "agent":
                    env.commit(arm)
            action = rng.uniform(-0.2, 0.2, size=env.action_space.shape).astype(np.float32)
            _, reward, terminated, truncated, info = env.step(action)
            who = int(info["acted_by"])
            arm_index = len(arms) - 1 if who == AGENT else who
            totals[arm_index] += float(reward)
            steps[arm_index] += 1
            episode_return += float(reward)
            done = terminated or truncated
        returns.append(episode_return)
        env.reset()
    env.close()
    return {
        "returns": returns,
        "counts": env.follow_counts(),
        "arms": arms,
        "mean_reward": dict(zip(arms, (totals / np.maximum(steps, 1)).tolist(), strict=True)),
    }


def _ucb(totals: np.ndarray, steps: np.ndarray) -> int:
    untried = np.flatnonzero(steps == 0)
    if untried.size:
        return int(untried[0])
    n = steps.sum()
    bonus = np.sqrt(2.0 * math.log(n) / steps)
    return int(np.argmax(totals / steps + bonus))


def main(argv: list[str] | None = None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--episodes", type=int, default=20)
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--commitment", type=int, default=5)
    args = parser.parse_args(argv)
    result = run(args.episodes, args.seed, args.commitment)
    counts: dict[str, int] = result["counts"]  # type: ignore[assignment]
    total = sum(counts.values())
    print(f"GuidedEnv(Hopper-v5), {args.episodes} episodes, commitment C={args.commitment}")
    print(f"{'who acted':<14}{'steps':>8}{'share':>8}{'reward/step':>13}")
    for arm in result["arms"]:  # type: ignore[union-attr,attr-defined]
        mean = result["mean_reward"][arm]  # type: ignore[index]
        print(f"{arm:<14}{counts[arm]:>8}{counts[arm] / total:>8.1%}{mean:>13.3f}")
    returns = np.asarray(result["returns"])
    print("episode returns:", " ".join(f"{r:.0f}" for r in returns))
    print(f"mean return {returns.mean():.1f}, last 5 episodes {returns[-5:].mean():.1f}")


if __name__ == "__main__":
    main()
