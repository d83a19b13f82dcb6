"""Stable-Baselines3's TD3 with and without advice, on Pendulum-v1, side by side.

The advice comes from a swing-up controller (energy pumping, then PD near the top) in a
GuidedEnv; the TD3 agent with advice stores the executed actions
(``ExecutedActionReplayBuffer``) and picks advice with its own critic (``LEASelection``, eq. 5
and commitment). Both are evaluated alone (deterministic, 10 episodes) at fixed points.

Run: ``python examples/sb3_with_advice.py --steps 10000 --seeds 3``
"""

from __future__ import annotations

import argparse
import warnings

import gymnasium as gym
import numpy as np
from stable_baselines3 import TD3
from stable_baselines3.common.callbacks import BaseCallback
from stable_baselines3.common.evaluation import evaluate_policy
from stable_baselines3.common.vec_env import DummyVecEnv, VecEnv

from adapters.agents.sb3 import ExecutedActionReplayBuffer, LEASelection
from advice_gym import CallableAdvisor, GuidedEnv


def swing_up(obs: np.ndarray) -> np.ndarray:
    """About -130 on Pendulum-v1 (theta'' = 15 sin(theta) + 3 u, energy 15 at the top)."""
    cos, velocity = obs[:, 0], obs[:, 2]
    energy = 0.5 * velocity**2 + 15.0 * cos
    pump = np.clip(0.5 * (15.0 - energy) * np.sign(velocity + 1e-6), -2.0, 2.0)
    balance = np.clip(-10.0 * np.arctan2(obs[:, 1], cos) - 2.0 * velocity, -2.0, 2.0)
    return np.where(cos > 0.85, balance, pump)[:, None]


class Evaluations(BaseCallback):
    """The agent's return alone every ``every`` steps."""

    def __init__(self, every: int) -> None:
        super().__init__()
        self.every = every
        self.returns: list[float] = []

    def _on_step(self) -> bool:
        if self.num_timesteps % self.every == 0:
            mean, _ = evaluate_policy(self.model, gym.make("Pendulum-v1"), n_eval_episodes=10)
            self.returns.append(float(np.mean(mean)))
        return True


def train(advice: bool, steps: int, seed: int, every: int) -> list[float]:
    """One run; its evaluation returns."""
    advisor = CallableAdvisor(swing_up, name="swing-up")
    venv: VecEnv = DummyVecEnv([lambda: GuidedEnv(gym.make("Pendulum-v1"), [advisor])])
    if advice:
        venv = LEASelection(venv, reuse_prob=0.2, seed=seed)
    model = TD3(
        "MlpPolicy",
        venv,
        seed=seed,
        learning_starts=1000,
        replay_buffer_class=ExecutedActionReplayBuffer,
    )
    if isinstance(venv, LEASelection):
        venv.attach(model)
    callback = Evaluations(every)
    model.learn(steps, callback=callback)
    return callback.returns


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--steps", type=int, default=10_000)
    parser.add_argument("--seeds", type=int, default=3)
    parser.add_argument("--every", type=int, default=2000)
    args = parser.parse_args()
    warnings.simplefilter("ignore")
    table = {
        name: np.array([train(advice, args.steps, s, args.every) for s in range(args.seeds)])
        for name, advice in (("TD3", False), ("TD3 + LEA selection", True))
    }
    points = [args.every * (i + 1) for i in range(args.steps // args.every)]
    print("| agent | " + " | ".join(f"{p} steps" for p in points) + " |")
    print("|---|" + "---|" * len(points))
    for name, returns in table.items():
        cells = [f"{m:.0f} ± {s:.0f}" for m, s in zip(returns.mean(0), returns.std(0), strict=True)]
        print(f"| {name} | " + " | ".join(cells) + " |")
    print(f"\nmean ± std over {args.seeds} seeds of the agent's return alone (10 episodes)")


if __name__ == "__main__":
    main()
