"""Training throughput on Hopper-v5: our DDPG vs Stable-Baselines3's DDPG, LEA-V vs our DDPG.

All runs: 256x256 actor and critic, batch 256, one update per environment step, Gaussian
exploration noise 0.1, one torch thread. Each configuration first fills its buffer with
``--warmup`` random steps (not timed), then takes ``--steps`` timed steps with updates.
Configurations run round-robin for ``--rounds`` rounds (median reported), so all see the same
machine. The arithmetic floor is the multiply-adds of one DDPG update divided by this
machine's measured float32 matrix-product rate.

Usage: ``python benchmarks/train_throughput.py [--steps 1500] [--warmup 1000] [--rounds 2]``
"""

from __future__ import annotations

import os

for _var in ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ.setdefault(_var, "1")

import argparse
import statistics
import tempfile
import time
import warnings

import gymnasium as gym
import numpy as np
import torch

from adapters.sweeps.machine import describe_machine
from advice_gym.algorithms import TrainConfig, Trainer, load_config
from advice_gym.algorithms.methods import method_named
from advice_gym.zoo import load_zoo

HIDDEN = [256, 256]
BATCH = 256


def hopper_config(
    method: str, total: int, warmup: int, out_dir: str, seed: int = 0, algorithm: str = "ddpg"
) -> TrainConfig:
    """The benchmarks' run: Hopper-v5, ``HIDDEN`` networks, batch ``BATCH``, one update per
    step after ``warmup`` random steps, no evaluation or checkpoint before the end."""
    return load_config(
        overrides={
            "env_id": "Hopper-v5",
            "seed": seed,
            "total_steps": total,
            "advice.method": method,
            "agent.algorithm": algorithm,
            "agent.hidden_sizes": HIDDEN,
            "agent.batch_size": BATCH,
            "agent.warmup_steps": warmup,
            "eval_every": 10**9,
            "eval_episodes": 1,
            "checkpoint_every": 10**9,
            "out_dir": out_dir,
            "progress": False,
            "tensorboard": False,
        }
    )


def ours(method: str, steps: int, warmup: int) -> float:
    """Seconds for ``steps`` steps with updates (after an untimed warm-up)."""
    config = hopper_config(method, warmup + steps, warmup, tempfile.mkdtemp())
    advisors = load_zoo("td3-Hopper*") if method_named(method).uses_advisors else []
    trainer = Trainer(config, advisors)
    trainer.run(resume=False, stop_after_steps=warmup)
    start = time.perf_counter()
    trainer.run(resume=False)
    return time.perf_counter() - start


def sb3_seconds(steps: int, warmup: int, algorithm: str = "ddpg") -> float | None:
    """Seconds for ``steps`` steps of SB3's DDPG (or TD3, with its own defaults for the delay
    and the target smoothing) with the same hyperparameters."""
    try:
        from stable_baselines3 import DDPG, TD3
        from stable_baselines3.common.noise import NormalActionNoise
    except ImportError:
        return None
    env = gym.make("Hopper-v5")
    model = {"ddpg": DDPG, "td3": TD3}[algorithm](
        "MlpPolicy",
        env,
        learning_starts=warmup,
        batch_size=BATCH,
        buffer_size=1_000_000,
        tau=0.005,
        gamma=0.99,
        train_freq=1,
        gradient_steps=1,
        learning_rate=3e-4,
        action_noise=NormalActionNoise(np.zeros(3), 0.1 * np.ones(3)),
        policy_kwargs={"net_arch": HIDDEN},
        verbose=0,
        seed=0,
        device="cpu",
    )
    model.learn(warmup)
    start = time.perf_counter()
    model.learn(steps, reset_num_timesteps=False)
    return time.perf_counter() - start


def ddpg_update_macs(obs: int = 11, act: int = 3, hidden: tuple[int, ...] = (256, 256)) -> int:
    """Multiply-adds of one DDPG update (forward and backward products of every layer)."""
    actor = list(zip((obs, *hidden), (*hidden, act), strict=True))
    critic = list(zip((obs + act, *hidden), (*hidden, 1), strict=True))

    def forward(layers: list[tuple[int, int]]) -> int:
        return sum(BATCH * i * o for i, o in layers)

    total = forward(actor) + forward(critic)  # target actor and target critic at s'
    total += 3 * forward(critic) - BATCH * critic[0][0] * critic[0][1]  # critic fwd + bwd
    total += forward(actor) + 2 * forward(critic)  # actor fwd, critic fwd + grad-input
    total += 3 * forward(actor) - BATCH * actor[0][0] * actor[0][1]  # actor bwd
    return total


def matmul_rate() -> float:
    """Multiply-adds per second of a 256x256x256 float32 product on one thread."""
    a, b = torch.randn(256, 256), torch.randn(256, 256)
    for _ in range(20):
        a @ b
    n = 400
    start = time.perf_counter()
    for _ in range(n):
        a @ b
    return n * 256**3 / (time.perf_counter() - start)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--steps", type=int, default=1500)
    parser.add_argument("--warmup", type=int, default=1000)
    parser.add_argument("--rounds", type=int, default=2)
    args = parser.parse_args()
    torch.set_num_threads(1)
    warnings.filterwarnings("ignore")

    configs = {
        "advice-gym DDPG": lambda: ours("none", args.steps, args.warmup),
        "advice-gym LEA-V (3 advisors + random)": lambda: ours("lea-v", args.steps, args.warmup),
        "advice-gym LEA-P (3 advisors + random)": lambda: ours("lea-p", args.steps, args.warmup),
        "Stable-Baselines3 DDPG": lambda: sb3_seconds(args.steps, args.warmup),
    }
    samples: dict[str, list[float]] = {name: [] for name in configs}
    for _ in range(args.rounds):
        for name, run in configs.items():
            seconds = run()
            if seconds is not None:
                samples[name].append(seconds)
    median = {name: statistics.median(s) for name, s in samples.items() if s}
    ms = {name: 1e3 * seconds / args.steps for name, seconds in median.items()}
    floor_ms = 1e3 * ddpg_update_macs() / matmul_rate()

    print(
        f"machine: {describe_machine()}, "
        f"torch {torch.__version__}, 1 thread; {args.steps} timed steps x {args.rounds} rounds"
    )
    print(
        f"arithmetic floor of one DDPG update: {ddpg_update_macs() / 1e6:.1f} M multiply-adds "
        f"= {floor_ms:.2f} ms at the measured {matmul_rate() / 1e9:.1f} G multiply-adds/s\n"
    )
    ddpg = ms["advice-gym DDPG"]
    print(
        f"| {'configuration':<40} | {'steps/s':>7} | {'ms/step':>7} | {'vs our DDPG':>11} "
        f"| {'vs floor':>8} |"
    )
    print(f"|{'-' * 42}|{'-' * 9}|{'-' * 9}|{'-' * 13}|{'-' * 10}|")
    for name, value in ms.items():
        print(
            f"| {name:<40} | {1e3 / value:>7.0f} | {value:>7.2f} | {value / ddpg:>11.2f} "
            f"| {value / floor_ms:>8.2f} |"
        )
    if "Stable-Baselines3 DDPG" in ms:
        print(f"\nour DDPG is {ms['Stable-Baselines3 DDPG'] / ddpg:.2f}x as fast as SB3's DDPG")


if __name__ == "__main__":
    main()
