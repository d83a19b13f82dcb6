"""The trainer's throughput targets, each measured and judged met or not met, in one table.

1. A 5-seed condition on 2 cores: TD3 with 5 seeds stacked in each of 2 processes against
   Stable-Baselines3's TD3 as 2 processes (target: 3x the seed-steps/s), and LEA-V against
   TD3 at the same stacking (target: 0.8x). Rates as in ``stacked_seeds.py``.
2. One DDPG update of one seed: ours against SB3's (target: 2x as fast), and against the
   arithmetic floor (its multiply-adds at this machine's measured product rate; target:
   within 1.5x). Updates only, on batches of 256 from a filled buffer, one thread.
3. The CPU-hours of the grids of ``experiments/modern/``: their training steps per method,
   divided by each method's measured rate per process (one core), one seed per process
   (before) and 5 stacked seeds per process where the method stacks (after). Hopper-v5
   rates for every task, evaluations aside. A figure, not a pass/fail target.
4. Learning unchanged on the new trainer: read from the committed stacked rerun of the
   learning-parity benchmark (``docs/results/learning-parity-stacked``, hours of CPU, not rerun
   here): per task, our IQM against the interval of SB3's runs; met when it lies inside it on
   every task.

Usage: ``python benchmarks/targets.py [--steps 300] [--warmup 500] [--updates 100]``
"""

from __future__ import annotations

import os

for _var in ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ.setdefault(_var, "1")

import argparse
import multiprocessing
import time
import warnings
from collections import Counter
from concurrent.futures import ProcessPoolExecutor
from pathlib import Path

import gymnasium as gym
import numpy as np
import torch
from learning_parity import parity_verdicts
from stacked_seeds import worker
from train_throughput import ddpg_update_macs, matmul_rate
from update_variants import filled_buffer

from adapters.sweeps.machine import describe_machine
from adapters.sweeps.spec import load_spec
from advice_gym.algorithms import TD3, AgentConfig, TrainConfig, load_config
from advice_gym.algorithms.stacked_trainer import stackable

ROOT = Path(__file__).resolve().parent.parent
SPECS = ROOT / "experiments" / "modern"
PARITY = ROOT / "docs" / "results" / "learning-parity-stacked"
STACK = 5


def our_update_ms(updates: int) -> float:
    """Milliseconds per DDPG update of our learner (256x256, batch 256)."""
    rng = np.random.default_rng(0)
    buffer = filled_buffer(rng)
    batches = [buffer.sample(256, rng) for _ in range(updates)]
    agent = TD3(11, gym.spaces.Box(-1.0, 1.0, (3,)), AgentConfig())
    agent.update(batches[0])
    start = time.perf_counter()
    for batch in batches:
        agent.update(batch)
    return 1e3 * (time.perf_counter() - start) / updates


def sb3_update_ms(updates: int, warmup: int) -> float | None:
    """Milliseconds per DDPG update of SB3 (``train``, same sizes), or ``None`` without SB3."""
    try:
        from stable_baselines3 import DDPG
    except ImportError:
        return None
    model = DDPG(
        "MlpPolicy",
        gym.make("Hopper-v5"),
        learning_starts=warmup,
        batch_size=256,
        train_freq=1,
        gradient_steps=1,
        policy_kwargs={"net_arch": [256, 256]},
        verbose=0,
        seed=0,
        device="cpu",
    )
    model.learn(warmup + 1)
    model.train(gradient_steps=1, batch_size=256)
    start = time.perf_counter()
    model.train(gradient_steps=updates, batch_size=256)
    return 1e3 * (time.perf_counter() - start) / updates


def grid_steps() -> Counter[str]:
    """Training steps of the modern grids, per method."""
    steps: Counter[str] = Counter()
    for path in sorted(SPECS.glob("*.yaml")):
        spec = load_spec(path)
        for run in spec.runs(Path("unused")):
            config = load_config(overrides=run.config_overrides(spec.base))
            steps[config.advice.method] += config.total_steps
    return steps


def rates(
    methods: list[str], steps: int, warmup: int, processes: int
) -> dict[tuple[str, int], float]:
    """Seed-steps/s per process of each ``(method, seeds per process)``, 2 processes at once
    (``("sb3", 1)``: SB3's TD3)."""
    jobs = [("sb3", 1)] + [(m, s) for m in methods for s in (1, STACK)]
    context = multiprocessing.get_context("spawn")
    measured: dict[tuple[str, int], float] = {}
    with ProcessPoolExecutor(max_workers=processes, mp_context=context) as pool:
        for method, seeds in jobs:
            if seeds > 1 and stackable(_config(method)) is not None:
                continue
            job = (method, "td3", seeds, steps, warmup)
            measured[(method, seeds)] = sum(pool.map(worker, [job] * processes)) / processes
    return measured


def _config(method: str) -> TrainConfig:
    return load_config(overrides={"advice.method": method, "agent.algorithm": "td3"})


def _judged(target: str, bound: str, ratio: float, met: bool) -> tuple[str, str, str, str]:
    """A row of the targets' table."""
    return target, bound, f"{ratio:.2f}x", "met" if met else "not met"


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--steps", type=int, default=300)
    parser.add_argument("--warmup", type=int, default=500)
    parser.add_argument("--updates", type=int, default=100)
    parser.add_argument("--processes", type=int, default=2)
    args = parser.parse_args()
    warnings.filterwarnings("ignore")
    torch.set_num_threads(1)
    steps = grid_steps()
    measured = rates(sorted(steps), args.steps, args.warmup, args.processes)
    ours_ms = our_update_ms(args.updates)
    sb3_ms = sb3_update_ms(args.updates, args.warmup)
    floor_ms = 1e3 * ddpg_update_macs() / matmul_rate()

    td3_stack, leav_stack = measured[("none", STACK)], measured[("lea-v", STACK)]
    versus_sb3, versus_td3 = td3_stack / measured[("sb3", 1)], leav_stack / td3_stack
    rows = [
        _judged(
            f"1. TD3, {STACK} stacked seeds per process, vs SB3's TD3 (seed-steps/s)",
            ">= 3x",
            versus_sb3,
            versus_sb3 >= 3,
        ),
        _judged(
            f"1. LEA-V vs TD3, both {STACK} stacked seeds per process",
            ">= 0.8x",
            versus_td3,
            versus_td3 >= 0.8,
        ),
    ]
    if sb3_ms is not None:
        rows.append(
            _judged(
                f"2. one DDPG update: SB3 {sb3_ms:.2f} ms / ours {ours_ms:.2f} ms",
                ">= 2x",
                sb3_ms / ours_ms,
                sb3_ms / ours_ms >= 2,
            )
        )
    rows.append(
        _judged(
            f"2. one DDPG update: ours / floor {floor_ms:.2f} ms",
            "<= 1.5x",
            ours_ms / floor_ms,
            ours_ms / floor_ms <= 1.5,
        )
    )
    before = sum(n / measured[(m, 1)] for m, n in steps.items()) / 3600
    after = sum(n / measured.get((m, STACK), measured[(m, 1)]) for m, n in steps.items()) / 3600
    rows.append(
        (
            f"3. modern grids ({sum(steps.values()):,} steps): CPU-hours before -> after",
            "-",
            f"{before:.1f} -> {after:.1f}",
            f"{before / after:.2f}x fewer",
        )
    )
    parity = parity_verdicts(PARITY)
    if any(" outside " in v for v in parity.values()):
        parity_verdict = "not met"
    elif parity and all(" inside " in v for v in parity.values()):
        parity_verdict = "met"
    else:
        parity_verdict = "not rerun"  # on some task, one side has no runs yet
    rows.append(
        (
            "4. learning parity on the new trainer, TD3 (IQM vs SB3's interval)",
            "inside SB3's interval",
            "; ".join(f"{env}: {v}" for env, v in parity.items()) or "-",
            parity_verdict,
        )
    )

    print(
        f"machine: {describe_machine()}, torch {torch.__version__}; {args.processes} processes "
        f"of 1 thread; {args.steps} timed steps after {args.warmup} random ones\n"
    )
    print("| method | seeds per process | seed-steps/s per process |")
    print("|---|---|---|")
    for (method, seeds), rate in measured.items():
        print(f"| {'SB3 TD3' if method == 'sb3' else method} | {seeds} | {rate:.1f} |")
    print()
    widths = [max(len(r[i]) for r in rows) for i in range(4)]
    header = ("target", "bound", "figure", "verdict")
    widths = [max(w, len(h)) for w, h in zip(widths, header, strict=True)]
    print("| " + " | ".join(h.ljust(w) for h, w in zip(header, widths, strict=True)) + " |")
    print("|" + "|".join("-" * (w + 2) for w in widths) + "|")
    for row in rows:
        print("| " + " | ".join(c.ljust(w) for c, w in zip(row, widths, strict=True)) + " |")


if __name__ == "__main__":
    main()
