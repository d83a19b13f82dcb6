"""Seeds in one process: aggregate training throughput of 2 processes, stacked or not.

Every configuration runs as 2 processes at once (one per core of a 2-core machine), each with
one torch thread, on Hopper-v5 with the hyperparameters of ``train_throughput.py`` (256x256,
batch 256, one update per environment step), DDPG or TD3 (``--algorithm``):

- Stable-Baselines3's DDPG or TD3, one seed per process;
- ours without advice, one seed per process (`Trainer`);
- ours without advice with ``S`` seeds per process (`StackedTrainer`), for each ``--stack``;
- with ``--method`` (e.g. ``lea-v``, with the zoo's ``td3-Hopper*`` advisors and the random
  one), that method alone and stacked alike.

A process's rate is seed-steps per second over ``--steps`` steps with updates, after
``--warmup`` random steps (ours: the time of a run of ``warmup + steps`` steps less that of a
run of ``warmup`` steps; SB3: the time of its second ``learn`` call). The table gives the sum
over the 2 processes, its ratio to SB3's, and a method's ratio to ours without advice at the
same stacking.

Usage: ``python benchmarks/stacked_seeds.py [--steps 500] [--warmup 1000] [--stack 2 4 8]
[--algorithm td3] [--method lea-v]``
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
from train_throughput import ddpg_update_macs, hopper_config, matmul_rate, sb3_seconds

from adapters.sweeps.machine import describe_machine
from advice_gym.algorithms import Trainer
from advice_gym.algorithms.methods import method_named
from advice_gym.algorithms.stacked_trainer import StackedTrainer
from advice_gym.zoo import load_zoo


def _ours_seconds(
    method: str, algorithm: str, seeds: int, total: int, warmup: int, stacked: bool
) -> float:
    entry = method_named(method)
    advisors = load_zoo("td3-Hopper*")[: entry.max_advisors] if entry.uses_advisors else []
    with tempfile.TemporaryDirectory() as root:
        configs = [
            hopper_config(method, total, warmup, f"{root}/seed{seed}", seed, algorithm)
            for seed in range(seeds)
        ]
        start = time.perf_counter()
        if stacked:
            StackedTrainer(configs, advisors).run(resume=False)
        else:
            Trainer(configs[0], advisors).run(resume=False)
        return time.perf_counter() - start


def worker(job: tuple[str, str, int, int, int]) -> float:
    """Seed-steps per second of one process: ``(method or "sb3", algorithm, seeds, steps,
    warmup)``; ``seeds`` above 1 are stacked."""
    method, algorithm, seeds, steps, warmup = job
    torch.set_num_threads(1)
    warnings.filterwarnings("ignore")
    if method == "sb3":
        seconds = sb3_seconds(steps, warmup, algorithm)
        return float("nan") if seconds is None else steps / seconds
    stacked = seeds > 1
    whole = _ours_seconds(method, algorithm, seeds, warmup + steps, warmup, stacked)
    random_part = _ours_seconds(method, algorithm, seeds, warmup, warmup, stacked)
    if whole <= random_part:
        raise RuntimeError(
            f"{method} with {seeds} seed(s): {steps} steps with updates took no measurable "
            "time beside the noise of the random ones; time more --steps"
        )
    return seeds * steps / (whole - random_part)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--steps", type=int, default=500)
    parser.add_argument("--warmup", type=int, default=1000)
    parser.add_argument("--stack", type=int, nargs="+", default=[2, 4, 8])
    parser.add_argument("--processes", type=int, default=2)
    parser.add_argument("--algorithm", choices=["ddpg", "td3"], default="ddpg")
    parser.add_argument("--method", default=None, help="a method with advice to compare too")
    args = parser.parse_args()
    name = args.algorithm.upper()
    sizes = [1, *args.stack]

    def per_process(s: int) -> str:
        return f"{s} seed per process" if s == 1 else f"{s} stacked seeds per process"

    # (label, role, job): role "sb3", "plain" (ours without advice) or "advice"
    rows = [(f"Stable-Baselines3 {name}, 1 seed per process", "sb3", ("sb3", args.algorithm, 1))]
    rows += [
        (f"advice-gym {name}, {per_process(s)}", "plain", ("none", args.algorithm, s))
        for s in sizes
    ]
    if args.method is not None:
        rows += [
            (
                f"advice-gym {args.method} ({name}), {per_process(s)}",
                "advice",
                (args.method, args.algorithm, s),
            )
            for s in sizes
        ]
    context = multiprocessing.get_context("spawn")
    rates: dict[str, float] = {}
    with ProcessPoolExecutor(max_workers=args.processes, mp_context=context) as pool:
        for label, _, (method, algorithm, seeds) in rows:
            job = (method, algorithm, seeds, args.steps, args.warmup)
            rates[label] = sum(pool.map(worker, [job] * args.processes))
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
    plain = {spec[2]: rates[label] for label, role, spec in rows if role == "plain"}
    header = ("configuration", "seed-steps/s", "vs SB3", "vs no advice")
    print(f"| {header[0]:<52} | {header[1]:>12} | {header[2]:>6} | {header[3]:>12} |")
    print(f"|{'-' * 54}|{'-' * 14}|{'-' * 8}|{'-' * 14}|")
    for label, role, spec in rows:
        rate = rates[label]
        versus = f"{rate / plain[spec[2]]:.2f}" if role == "advice" else "-"
        print(f"| {label:<52} | {rate:>12.1f} | {rate / sb3:>6.2f} | {versus:>12} |")


if __name__ == "__main__":
    main()
