"""Seeds in one process: aggregate training throughput of 2 processes, stacked or not.

Every configuration runs as 2 processes at once (one per core of a 2-core machine), each with
one torch thread, on Hopper-v5 with the hyperparameters of ``train_throughput.py`` (DDPG,
256x256, batch 256, one update per environment step):

- Stable-Baselines3's DDPG, one seed per process;
- our DDPG, one seed per process (`Trainer`);
- our DDPG with ``S`` seeds per process (`StackedTrainer`), for each ``--stack`` size.

A process's rate is seed-steps per second over ``--steps`` steps with updates, after
``--warmup`` random steps (ours: the time of a run of ``warmup + steps`` steps less that of a
run of ``warmup`` steps; SB3: the time of its second ``learn`` call). The table gives the sum
over the 2 processes, and its ratio to SB3's.

Usage: ``python benchmarks/stacked_seeds.py [--steps 500] [--warmup 1000] [--stack 2 4 8]``
"""

from __future__ import annotations

import os

for _var in ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ.setdefault(_var, "1")

import argparse
import multiprocessing
import tempfile
import time
import warnings
from concurrent.futures import ProcessPoolExecutor

import torch
from train_throughput import ddpg_update_macs, hopper_config, matmul_rate, sb3_ddpg

from adapters.sweeps.machine import describe_machine
from advice_gym.algorithms import Trainer
from advice_gym.algorithms.stacked_trainer import StackedTrainer


def _ours_seconds(seeds: int, total: int, warmup: int, stacked: bool) -> float:
    with tempfile.TemporaryDirectory() as root:
        configs = [
            hopper_config("none", total, warmup, f"{root}/seed{seed}", seed)
            for seed in range(seeds)
        ]
        start = time.perf_counter()
        if stacked:
            StackedTrainer(configs).run(resume=False)
        else:
            Trainer(configs[0]).run(resume=False)
        return time.perf_counter() - start


def worker(job: tuple[str, int, int, int]) -> float:
    """Seed-steps per second of one process: ``(kind, seeds, steps, warmup)``."""
    kind, seeds, steps, warmup = job
    torch.set_num_threads(1)
    warnings.filterwarnings("ignore")
    if kind == "sb3":
        seconds = sb3_ddpg(steps, warmup)
        return float("nan") if seconds is None else steps / seconds
    stacked = kind == "stacked"
    whole = _ours_seconds(seeds, warmup + steps, warmup, stacked)
    random_part = _ours_seconds(seeds, warmup, warmup, stacked)
    return seeds * steps / (whole - random_part)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--steps", type=int, default=500)
    parser.add_argument("--warmup", type=int, default=1000)
    parser.add_argument("--stack", type=int, nargs="+", default=[2, 4, 8])
    parser.add_argument("--processes", type=int, default=2)
    args = parser.parse_args()
    rows = [
        ("Stable-Baselines3 DDPG, 1 seed per process", ("sb3", 1, args.steps, args.warmup)),
        ("advice-gym DDPG, 1 seed per process", ("ours", 1, args.steps, args.warmup)),
    ] + [
        (f"advice-gym DDPG, {s} stacked seeds per process", ("stacked", s, args.steps, args.warmup))
        for s in args.stack
    ]
    context = multiprocessing.get_context("spawn")
    rates: dict[str, float] = {}
    with ProcessPoolExecutor(max_workers=args.processes, mp_context=context) as pool:
        for name, job in rows:
            rates[name] = sum(pool.map(worker, [job] * args.processes))
    torch.set_num_threads(1)
    floor_ms = 1e3 * ddpg_update_macs() / matmul_rate()
    print(
        f"machine: {describe_machine()}, "
        f"torch {torch.__version__}; {args.processes} processes of 1 thread; "
        f"{args.steps} timed steps after {args.warmup} random ones"
    )
    print(
        f"arithmetic floor of one DDPG update: {floor_ms:.2f} ms, so at most "
        f"{args.processes * 1e3 / floor_ms:.0f} seed-steps/s from {args.processes} processes\n"
    )
    sb3 = rates[rows[0][0]]
    print(f"| {'configuration':<46} | {'seed-steps/s':>12} | {'vs SB3':>6} |")
    print(f"|{'-' * 48}|{'-' * 14}|{'-' * 8}|")
    for name, rate in rates.items():
        print(f"| {name:<46} | {rate:>12.1f} | {rate / sb3:>6.2f} |")


if __name__ == "__main__":
    main()
