"""LEA-V against DDPG on Hopper-v5, with the shipped advisor library, in one file (the README's
main job before the sweep specs existed).

The library is the shipped TD3 advisors for Hopper (``advice_gym/zoo/td3-Hopper*``, trained on
source tasks with other dynamics than the target's; ``advice-gym zoo`` lists them and their
measured returns) plus the random advisor.
Both runs share every hyperparameter (DDPG, 256x256, batch 256, one update per step) and run
side by side, one process each. Outputs: a ``metrics.csv`` per run, ``curves.png``, and a
summary table (printed, and written to ``summary.md``).

Run: ``python examples/lea_vs_ddpg.py --steps 40000 --seeds 1 --out runs/lea-vs-ddpg``
"""

from __future__ import annotations

import argparse
import csv
import multiprocessing
import time
from concurrent.futures import ProcessPoolExecutor
from pathlib import Path

import numpy as np

METHODS = {"LEA-V": "lea-v", "DDPG": "none"}
LIBRARY = "td3-Hopper*"
"""The shipped advisors of the main job (a pattern of ``advice_gym.zoo.zoo_files``)."""


def train_one(label: str, seed: int, steps: int, out: Path, progress: bool) -> Path:
    """Train one (method, seed) run in this process; return its folder."""
    from advice_gym.algorithms import Trainer, load_config
    from advice_gym.algorithms.methods import method_named
    from advice_gym.zoo import load_zoo

    method = METHODS[label]
    config = load_config(
        overrides={
            "env_id": "Hopper-v5",
            "total_steps": steps,
            "seed": seed,
            "advice.method": method,
            "eval_every": max(steps // 20, 1),
            "eval_episodes": 5,
            "checkpoint_every": max(steps // 4, 1),
            "out_dir": str(out / method / f"seed{seed}"),
            "progress": progress,
            "tensorboard": True,
        }
    )
    advisors = load_zoo(LIBRARY) if method_named(method).uses_advisors else []
    Trainer(config, advisors).run()
    return Path(config.out_dir)


def summarise(runs: dict[str, list[Path]], threshold: float) -> list[dict[str, object]]:
    """One summary row per method, from the runs' metrics."""
    rows = []
    for label, folders in runs.items():
        finals, bests, hits, advised, rates = [], [], [], [], []
        for folder in folders:
            with (folder / "metrics.csv").open() as handle:
                metrics = list(csv.DictReader(handle))
            returns = np.array([float(m["eval_return"]) for m in metrics])
            steps = np.array([int(m["step"]) for m in metrics])
            finals.append(returns[-1])
            bests.append(returns.max())
            reached = np.flatnonzero(returns >= threshold)
            hits.append(int(steps[reached[0]]) if reached.size else None)
            advisor_cols = [
                k for k in metrics[0] if k.startswith("acted_") and k != "acted_student"
            ]
            advised.append(np.mean([sum(float(m[c]) for c in advisor_cols) for m in metrics]))
            rates.append(float(metrics[-1]["steps_per_s"]))
        reached_all = [h for h in hits if h is not None]
        rows.append(
            {
                "method": label,
                "seeds": len(folders),
                "final return": f"{np.mean(finals):.0f}",
                "best return": f"{np.mean(bests):.0f}",
                f"steps to {threshold:.0f}": (
                    f"{np.mean(reached_all):.0f}" if reached_all else "not reached"
                )
                + (f" ({len(reached_all)}/{len(hits)} seeds)" if len(hits) > 1 else ""),
                "advisors acted": f"{np.mean(advised):.1%}",
                "steps/s": f"{np.mean(rates):.0f}",
            }
        )
    return rows


def markdown(rows: list[dict[str, object]]) -> str:
    """A markdown table of the rows."""
    keys = list(rows[0])
    lines = ["| " + " | ".join(keys) + " |", "|" + "|".join("---" for _ in keys) + "|"]
    lines += ["| " + " | ".join(str(r[k]) for k in keys) + " |" for r in rows]
    return "\n".join(lines)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--steps", type=int, default=40_000)
    parser.add_argument("--seeds", type=int, default=1)
    parser.add_argument("--workers", type=int, default=2, help="parallel runs (one core each)")
    parser.add_argument("--threshold", type=float, default=300.0)
    parser.add_argument("--out", type=Path, default=Path("runs/lea-vs-ddpg"))
    args = parser.parse_args()

    from adapters.sweeps.curves import plot_curves
    from advice_gym.zoo import zoo_files

    library = zoo_files(LIBRARY)
    print("advisors:", ", ".join(p.stem for p in library), "+ random")
    jobs = [(label, seed) for seed in range(args.seeds) for label in METHODS]
    started = time.perf_counter()
    context = multiprocessing.get_context("spawn")
    with ProcessPoolExecutor(max_workers=args.workers, mp_context=context) as pool:
        futures = {
            job: pool.submit(train_one, job[0], job[1], args.steps, args.out, i == 0)
            for i, job in enumerate(jobs)
        }
        folders = {job: future.result() for job, future in futures.items()}
    runs = {label: [folders[(label, s)] for s in range(args.seeds)] for label in METHODS}
    png = plot_curves(
        {label: [folder / "metrics.csv" for folder in paths] for label, paths in runs.items()},
        args.out / "curves.png",
        title=f"Hopper-v5: LEA-V ({len(library)} TD3 advisors + random) vs DDPG",
        span=5,
    )
    table = markdown(summarise(runs, args.threshold))
    command = (
        f"python examples/lea_vs_ddpg.py --steps {args.steps} --seeds {args.seeds} --out {args.out}"
    )
    (args.out / "summary.md").write_text(f"{table}\n\nCommand: `{command}`\n")
    print(f"\n{table}\n")
    print(
        f"wall time {time.perf_counter() - started:.0f} s; curves: {png}; "
        f"metrics: {args.out}/<method>/seed<k>/metrics.csv; summary: {args.out / 'summary.md'}"
    )


if __name__ == "__main__":
    main()
