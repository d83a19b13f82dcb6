"""Run a sweep's runs in a pool of processes, resumably.

A finished run (its ``done.json`` exists) is skipped; an interrupted one continues from its
checkpoint; a failing one does not stop the others and is reported at the end with its error
and its ``error.log``. Several invocations, or machines sharing the folder, can complete one
sweep between them.
"""

from __future__ import annotations

import json
import multiprocessing
import time
import traceback
from concurrent.futures import FIRST_COMPLETED, Future, ProcessPoolExecutor, wait
from dataclasses import dataclass
from functools import partial
from pathlib import Path
from typing import Any

from adapters.experiments.spec import Run, SweepSpec

__all__ = ["RunOutcome", "run_one", "run_sweep"]

DONE = "done.json"


@dataclass(frozen=True)
class RunOutcome:
    """How one run ended: ``status`` is ``"done"``, ``"skipped"`` (done before) or ``"failed"``."""

    run_id: str
    status: str
    error: str | None = None
    log: Path | None = None


def run_one(run: Run, base: dict[str, Any], threads: int = 1) -> RunOutcome:
    """Train one run to its end (resuming from its checkpoint); never raises."""
    if (run.folder / DONE).exists():
        return RunOutcome(run.id, "skipped")
    try:
        import torch

        from adapters.formats import library_for_config
        from adapters.source_tasks import make_task
        from advice_gym.algorithms import Trainer, load_config

        torch.set_num_threads(threads)
        config = load_config(overrides={**run.config_overrides(base), "threads": threads})
        run.folder.mkdir(parents=True, exist_ok=True)
        (run.folder / "config.json").write_text(
            json.dumps(config.model_dump(mode="json"), indent=2) + "\n"
        )
        advisors = library_for_config(config)
        factory = partial(make_task, config.env_id, **config.env_kwargs)
        result = Trainer(config, advisors, env_factory=factory).run()
        summary = {
            "run": run.id,
            "steps": result.steps,
            "final_return": result.final_return,
            "train_seconds": result.train_seconds,
        }
        (run.folder / DONE).write_text(json.dumps(summary, indent=2) + "\n")
        return RunOutcome(run.id, "done")
    except Exception as exc:  # a failing run is reported, the sweep goes on
        run.folder.mkdir(parents=True, exist_ok=True)
        log = run.folder / "error.log"
        log.write_text(traceback.format_exc())
        first = str(exc).strip().splitlines()[0] if str(exc).strip() else ""
        return RunOutcome(run.id, "failed", f"{type(exc).__name__}: {first}", log)


def run_sweep(
    spec: SweepSpec,
    root: Path,
    *,
    jobs: int = 1,
    progress: bool = True,
) -> list[RunOutcome]:
    """Run every run of ``spec`` under ``root`` with ``jobs`` processes (one torch thread each).

    Returns:
        One outcome per run, in the spec's order.
    """
    runs = spec.runs(root)
    root.mkdir(parents=True, exist_ok=True)
    (root / "spec.json").write_text(spec.model_dump_json(indent=2) + "\n")
    bar = _bar(len(runs), progress)
    outcomes: dict[str, RunOutcome] = {}
    pending = [r for r in runs if not (r.folder / DONE).exists()]
    for r in runs:
        if r not in pending:
            outcomes[r.id] = RunOutcome(r.id, "skipped")
    bar.update(len(outcomes))
    started = time.perf_counter()
    context = multiprocessing.get_context("spawn")
    with ProcessPoolExecutor(max_workers=max(1, jobs), mp_context=context) as pool:
        futures: dict[Future[RunOutcome], Run] = {
            pool.submit(run_one, r, spec.base): r for r in pending
        }
        remaining = set(futures)
        while remaining:
            finished, remaining = wait(remaining, return_when=FIRST_COMPLETED)
            for future in finished:
                outcome = future.result()
                outcomes[outcome.run_id] = outcome
                bar.update(1)
            done_here = len(pending) - len(remaining)
            per_run = (time.perf_counter() - started) / max(1, done_here)
            bar.set_postfix(
                running=min(jobs, len(remaining)),
                failed=sum(o.status == "failed" for o in outcomes.values()),
                eta=f"{per_run * len(remaining) / max(1, jobs) / 60:.0f}min",
            )
    bar.close()
    return [outcomes[r.id] for r in runs]


def _bar(total: int, enabled: bool) -> Any:
    from tqdm import tqdm

    return tqdm(total=total, unit="run", desc="sweep", disable=not enabled, dynamic_ncols=True)
