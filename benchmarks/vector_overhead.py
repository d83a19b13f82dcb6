"""Per-sub-env-step cost of advice on a vector env, side by side in one run.

Hopper-v5 in a ``SyncVectorEnv`` of ``N`` sub-envs, stepped with pre-drawn actions: bare; with
``GuidedVectorEnv`` (the library evaluated once per step on the ``N`` observations); and with a
``GuidedEnv`` in every sub-env (``N`` evaluations of one observation). Three TD3-shaped MLP
advisors (256x256). Configurations run round-robin; the median of the rounds is reported, with
ratios to the bare vector env of the same run.

Usage: ``python benchmarks/vector_overhead.py [--envs 8] [--steps 3000] [--rounds 5]``
"""

from __future__ import annotations

import os

for _var in ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ.setdefault(_var, "1")

import argparse
import statistics
import time
from collections.abc import Callable

import gymnasium as gym
import numpy as np
from guided_env_overhead import mlp_advisor

from adapters.sweeps.machine import describe_machine
from advice_gym import GuidedEnv, GuidedVectorEnv


def _advisors() -> list:
    return [mlp_advisor(f"mlp{k}", seed=k) for k in range(3)]


def configurations(n: int) -> dict[str, Callable[[], gym.vector.VectorEnv]]:
    """The vector envs to compare, by name."""
    return {
        "bare SyncVectorEnv": lambda: gym.vector.SyncVectorEnv([lambda: gym.make("Hopper-v5")] * n),
        "GuidedVectorEnv, 3 MLPs (batched)": lambda: GuidedVectorEnv(
            gym.vector.SyncVectorEnv([lambda: gym.make("Hopper-v5")] * n),
            _advisors(),
            random_advisor=False,
        ),
        "GuidedEnv per sub-env, 3 MLPs": lambda: gym.vector.SyncVectorEnv(
            [lambda: GuidedEnv(gym.make("Hopper-v5"), _advisors(), random_advisor=False)] * n
        ),
    }


def seconds_per_step(make: Callable[[], gym.vector.VectorEnv], actions: np.ndarray) -> float:
    """Wall seconds per vector step over the pre-drawn actions."""
    envs = make()
    envs.reset(seed=0)
    start = time.perf_counter()
    for action in actions:
        envs.step(action)
    elapsed = time.perf_counter() - start
    envs.close()
    return elapsed / len(actions)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--envs", type=int, default=8)
    parser.add_argument("--steps", type=int, default=3000)
    parser.add_argument("--rounds", type=int, default=5)
    args = parser.parse_args()
    actions = np.random.default_rng(0).uniform(-1, 1, (args.steps, args.envs, 3))
    actions = actions.astype(np.float32)
    configs = configurations(args.envs)
    times: dict[str, list[float]] = {name: [] for name in configs}
    for _ in range(args.rounds):
        for name, make in configs.items():
            times[name].append(seconds_per_step(make, actions))
    bare = statistics.median(times["bare SyncVectorEnv"])
    print(f"machine: {describe_machine()}")
    print(f"N = {args.envs} sub-envs, {args.steps} steps x {args.rounds} rounds\n")
    print("| configuration | us per sub-env step | ratio to bare |")
    print("|---|---|---|")
    for name, samples in times.items():
        median = statistics.median(samples)
        print(f"| {name} | {1e6 * median / args.envs:.1f} | {median / bare:.2f} |")


if __name__ == "__main__":
    main()
