"""Run a sweep's runs in a pool of processes, resumably.

A finished run (its ``done.json`` exists) is skipped; an interrupted one continues from its
checkpoint; a failing one does not stop the others and is reported at the end with its error
and its ``error.log``. Several invocations, or machines sharing the folder, can complete one
sweep between them, at the same time too: a run in progress holds ``running.json`` (its host
and process), and another sweep leaves that run to it. A lock left by a process of this host
that no longer exists is taken over.
"""

from __future__ import annotations

import json
import multiprocessing
import os
import socket
import time
import traceback
from concurrent.futures import FIRST_COMPLETED, Future, ProcessPoolExecutor, wait
from concurrent.futures.process import BrokenProcessPool
from dataclasses import dataclass
from functools import partial
from pathlib import Path
from typing import Any

from adapters._optional import require
from adapters.experiments.spec import Run, SweepSpec

__all__ = ["RunOutcome", "run_one", "run_sweep"]

DONE = "done.json"
LOCK = "running.json"


@dataclass(frozen=True)
class RunOutcome:
    """How one run ended: ``status`` is ``"done"``, ``"skipped"`` (done before), ``"failed"``,
    or ``"busy"`` (another process is running it; ``error`` says which)."""

    run_id: str
    status: str
    error: str | None = None
    log: Path | None = None


def run_one(run: Run, base: dict[str, Any], threads: int = 1) -> RunOutcome:
    """Train one run to its end (resuming from its checkpoint); never raises."""
    if (run.folder / DONE).exists():
        return RunOutcome(run.id, "skipped")
    holder = _claim(run.folder / LOCK)
    if holder is not None:
        return RunOutcome(run.id, "busy", holder)
    try:
        if (run.folder / DONE).exists():  # finished by its holder since the first look
            return RunOutcome(run.id, "skipped")
        return _train(run, base, threads)
    finally:
        (run.folder / LOCK).unlink(missing_ok=True)


def _claim(lock: Path) -> str | None:
    """Take a run's lock: ``None`` when taken, else who holds it."""
    lock.parent.mkdir(parents=True, exist_ok=True)
    me = {"host": socket.gethostname(), "pid": os.getpid()}
    for _ in range(2):
        try:
            fd = os.open(lock, os.O_CREAT | os.O_EXCL | os.O_WRONLY)
        except FileExistsError:
            try:
                holder = json.loads(lock.read_text())
            except (OSError, ValueError):  # being written, or removed meanwhile
                holder = {}
            if holder.get("host") == me["host"] and not _alive(int(holder.get("pid", -1))):
                lock.unlink(missing_ok=True)  # its process is gone: take the run over
                continue
            return (
                f"running in process {holder.get('pid', '?')} on {holder.get('host', '?')} "
                f"(delete {lock} if it is not)"
            )
        with os.fdopen(fd, "w") as out:
            json.dump(me, out)
        return None
    return f"{lock} is being taken by another process"


def _alive(pid: int) -> bool:
    """Whether a process of this host has that id."""
    if pid <= 0:
        return False
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except PermissionError:  # someone else's process
        return True
    return True


def _train(run: Run, base: dict[str, Any], threads: int) -> RunOutcome:
    """`run_one` once the run's lock is held."""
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
    backend: str = "local",
    address: str | None = None,
) -> list[RunOutcome]:
    """Run every run of ``spec`` under ``root``, each with one torch thread.

    Args:
        spec: the sweep.
        root: its folder (on a file system every worker sees, for Ray).
        jobs: ``local``: the number of processes; 1 runs every run in this process, one
            after the other (and sets its torch threads to one).
        progress: show one progress line.
        backend: ``local`` (a pool of processes) or ``ray`` (one Ray task of one CPU per run).
        address: ``ray``: the address of an existing cluster (default: start a local one).

    Returns:
        One outcome per run, in the spec's order.
    """
    if backend not in ("local", "ray"):
        raise ValueError(f"unknown backend {backend!r}; choose 'local' or 'ray'")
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

    def record(outcome: RunOutcome, remaining: int, parallel: int) -> None:
        outcomes[outcome.run_id] = outcome
        bar.update(1)
        per_run = (time.perf_counter() - started) / max(1, len(pending) - remaining)
        bar.set_postfix(
            running=min(parallel, remaining),
            failed=sum(o.status == "failed" for o in outcomes.values()),
            eta=f"{per_run * remaining / max(1, parallel) / 60:.0f}min",
        )

    if backend == "ray":
        _run_on_ray(pending, spec.base, address, record)
    elif jobs <= 1:  # in this process, one run after the other
        for i, r in enumerate(pending):
            record(run_one(r, spec.base), len(pending) - i - 1, 1)
    else:
        _run_in_pool(pending, spec.base, jobs, record)
    bar.close()
    return [outcomes[r.id] for r in runs]


def _run_in_pool(pending: list[Run], base: dict[str, Any], jobs: int, record: Any) -> None:
    """Each run in one of ``jobs`` fresh processes; the outcomes as they come."""
    context = multiprocessing.get_context("spawn")
    with ProcessPoolExecutor(max_workers=jobs, mp_context=context) as pool:
        futures: set[Future[RunOutcome]] = {pool.submit(run_one, r, base) for r in pending}
        while futures:
            finished, futures = wait(futures, return_when=FIRST_COMPLETED)
            for future in finished:
                try:
                    outcome = future.result()
                except BrokenProcessPool:
                    raise RuntimeError(
                        "a sweep worker process died before its run could report (killed, out "
                        "of memory, or a script that starts a sweep outside an "
                        "`if __name__ == '__main__':` block, which every worker re-imports); "
                        "the finished runs are kept: run the sweep again to go on"
                    ) from None
                record(outcome, len(futures), jobs)


def _run_on_ray(pending: list[Run], base: dict[str, Any], address: str | None, record: Any) -> None:
    """Each run as a Ray task of one CPU; the outcomes as they come."""
    ray = require("ray", "ray", "The Ray backend of advice-gym sweep")
    if not ray.is_initialized():
        ray.init(address=address, include_dashboard=False, logging_level="ERROR")
    cpus = int(ray.cluster_resources().get("CPU", 1))
    task = ray.remote(num_cpus=1)(run_one)
    refs = [task.remote(r, base) for r in pending]
    while refs:
        finished, refs = ray.wait(refs, num_returns=1)
        record(ray.get(finished[0]), len(refs), cpus)


def _bar(total: int, enabled: bool) -> Any:
    from tqdm import tqdm

    return tqdm(total=total, unit="run", desc="sweep", disable=not enabled, dynamic_ncols=True)
