"""Run a sweep's runs in a pool of processes, resumably.

A finished run (its ``done.json`` exists) is skipped; an interrupted one continues from its
checkpoint; a failing one does not stop the others and is reported at the end with its error
and its ``error.log``. Several invocations, or machines sharing the folder, can complete one
sweep between them, at the same time too: a run in progress holds ``running.json`` (its host
and process), and another sweep leaves that run to it. A lock left by a process of this host
that no longer exists is taken over. On Ray, tasks train in folders of their own nodes and
send their runs' results back to the driver (`run_elsewhere`).
"""

from __future__ import annotations

import json
import multiprocessing
import os
import socket
import traceback
from collections.abc import Sequence
from concurrent.futures import FIRST_COMPLETED, Future, ProcessPoolExecutor, wait
from concurrent.futures.process import BrokenProcessPool
from dataclasses import dataclass
from functools import partial
from pathlib import Path
from typing import Any

from adapters._optional import require
from adapters.sweeps.checks import check_runs
from adapters.sweeps.record import check_folder, record_spec
from adapters.sweeps.spec import Run, SweepSpec
from advice_gym.errors import one_line

__all__ = ["RunOutcome", "run_one", "run_stack", "run_sweep", "select_runs", "stacks"]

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
    return run_stack([run], base, threads)[0]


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


def run_stack(runs: Sequence[Run], base: dict[str, Any], threads: int = 1) -> list[RunOutcome]:
    """Train ``runs`` to their end: one alone, or the seeds of one condition together in this
    process, their learners stacked (`StackedTrainer`). Runs done before, or held by another
    process, are left out. Never raises: a failure fails every run of the stack."""
    outcomes: list[RunOutcome] = []
    held: list[Run] = []
    for run in runs:
        if (run.folder / DONE).exists():
            outcomes.append(RunOutcome(run.id, "skipped"))
            continue
        holder = _claim(run.folder / LOCK)
        if holder is not None:
            outcomes.append(RunOutcome(run.id, "busy", holder))
        elif (run.folder / DONE).exists():  # finished by its holder since the first look
            (run.folder / LOCK).unlink(missing_ok=True)
            outcomes.append(RunOutcome(run.id, "skipped"))
        else:
            held.append(run)
    try:
        if held:
            outcomes += _train(held, base, threads)
    finally:
        for run in held:
            (run.folder / LOCK).unlink(missing_ok=True)
    return outcomes


def _train(runs: Sequence[Run], base: dict[str, Any], threads: int) -> list[RunOutcome]:
    """Train ``runs`` (one, or the seeds of one condition, stacked) once their locks are
    held; a failure is written to each run's ``error.log``."""
    try:
        import torch

        from adapters.runs import library_for_config
        from adapters.source_tasks import make_task
        from advice_gym.algorithms import Trainer, load_config
        from advice_gym.algorithms.stacked_trainer import StackedTrainer

        torch.set_num_threads(threads)
        configs = [
            load_config(overrides={**run.config_overrides(base), "threads": threads})
            for run in runs
        ]
        for run, config in zip(runs, configs, strict=True):
            run.folder.mkdir(parents=True, exist_ok=True)
            (run.folder / "config.json").write_text(
                json.dumps(config.model_dump(mode="json"), indent=2) + "\n"
            )
        advisors = library_for_config(configs[0])
        factory = partial(make_task, configs[0].env_id, **configs[0].env_kwargs)
        if len(runs) == 1:
            results = [Trainer(configs[0], advisors, env_factory=factory).run()]
        else:
            results = StackedTrainer(configs, advisors, env_factory=factory).run()
        for run, result in zip(runs, results, strict=True):
            written = run.folder / DONE  # the trainer's record, completed here
            summary: dict[str, Any] = json.loads(written.read_text()) if written.exists() else {}
            summary |= {
                "run": run.id,
                "steps": result.steps,
                "final_return": result.final_return,
                "train_seconds": result.train_seconds,
                "cpu_seconds": result.cpu_seconds,
            }
            if len(runs) > 1:
                summary["stacked_with"] = [r.id for r in runs if r is not run]
            (run.folder / DONE).write_text(json.dumps(summary, indent=2) + "\n")
        return [RunOutcome(run.id, "done") for run in runs]
    except Exception as exc:  # a failing run is reported, the sweep goes on
        first = one_line(exc)
        outcomes = []
        for run in runs:
            run.folder.mkdir(parents=True, exist_ok=True)
            log = run.folder / "error.log"
            log.write_text(traceback.format_exc())
            outcomes.append(RunOutcome(run.id, "failed", f"{type(exc).__name__}: {first}", log))
        return outcomes


def stacks(runs: Sequence[Run], base: dict[str, Any], seeds_per_stack: int) -> list[list[Run]]:
    """``runs`` as jobs: the seeds of a condition whose method can be stacked (see
    `stackable`) in groups of up to ``seeds_per_stack``, every other run alone; in the order
    of each job's first run."""
    from advice_gym.algorithms import load_config
    from advice_gym.algorithms.stacked_trainer import stackable

    jobs: list[list[Run]] = []
    open_job: dict[tuple[str, str, str], list[Run]] = {}
    for run in runs:
        job = open_job.get(run.condition)
        if job is not None and len(job) < seeds_per_stack:
            job.append(run)
            continue
        jobs.append([run])
        if seeds_per_stack > 1:
            config = load_config(overrides=run.config_overrides(base))
            if stackable(config) is None:
                open_job[run.condition] = jobs[-1]
    return jobs


def run_sweep(
    spec: SweepSpec,
    root: Path,
    *,
    jobs: int = 1,
    progress: bool = True,
    backend: str = "local",
    address: str | None = None,
    seeds_per_stack: int = 1,
    only: Sequence[str] = (),
    seeds: Sequence[int] = (),
    checkpoints: Path | None = None,
    retries: int = 2,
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
        seeds_per_stack: train up to this many seeds of a condition in one process, stacked
            (runs with ``max_episodes`` go alone; see `stacks`).
        only: glob patterns over ``method/library/variant``: train only the runs of the
            conditions they match now (the spec and its checks still cover every run).
        seeds: train only these seeds of the spec now (all of them when empty), so that a
            sitting can ask for exactly the runs that fit in it.
        checkpoints: ``ray``: a folder every node sees, where each task trains its run and
            checkpoints it, so that a retried task resumes; ``None`` (no shared file system):
            each task trains in a folder of its own on its node, and a retried task starts
            over. Either way a run's results (metrics, configuration, done record, students,
            TensorBoard events) come back to the driver through Ray's object store and are
            written under ``root``.
        retries: ``ray``: how many times a task lost with its node is run again.

    Returns:
        One outcome per run, in the spec's order.
    """
    if backend not in ("local", "ray"):
        raise ValueError(f"unknown backend {backend!r}; choose 'local' or 'ray'")
    runs = spec.runs(root)
    check_folder(spec, root, runs)
    check_runs(spec, runs)
    selected = select_runs(runs, only, seeds)
    pending = [r for r in selected if not (r.folder / DONE).exists()]
    record_spec(spec, root, added=sum(not r.folder.exists() for r in runs))
    outcomes: dict[str, RunOutcome] = {
        r.id: RunOutcome(r.id, "skipped") for r in selected if r not in pending
    }
    bar = _StepProgress(pending, spec.base, progress)

    def record(outcome: RunOutcome, remaining: int, parallel: int) -> None:
        outcomes[outcome.run_id] = outcome
        bar.refresh(failed=sum(o.status == "failed" for o in outcomes.values()))

    jobs_to_run = stacks(pending, spec.base, seeds_per_stack)
    if backend == "ray":
        _run_on_ray(jobs_to_run, spec.base, address, record, checkpoints, retries)
    elif jobs <= 1:  # in this process, one job after the other
        left = len(pending)
        for job in jobs_to_run:
            for outcome in run_stack(job, spec.base):
                left -= 1
                record(outcome, left, 1)
    else:
        _run_in_pool(jobs_to_run, spec.base, jobs, record)
    bar.close()
    return [outcomes[r.id] for r in selected]


def select_runs(
    runs: Sequence[Run], only: Sequence[str] = (), seeds: Sequence[int] = ()
) -> list[Run]:
    """The runs whose condition ``method/library/variant`` matches one of ``only`` and whose
    seed is one of ``seeds`` (an empty filter selects every run).

    Raises:
        ValueError: a pattern that matches no condition, or a seed the spec does not have.

    >>> from adapters.sweeps.spec import Run
    >>> runs = [Run(m, "strong", "default", s, Path(m), (), {}) for m in ("none", "lea-v")
    ...         for s in (0, 1, 2)]
    >>> [r.id for r in select_runs(runs, ["lea-v/*"], [0, 2])]
    ['lea-v/strong/default/seed0', 'lea-v/strong/default/seed2']
    >>> select_runs(runs, seeds=[7])
    Traceback (most recent call last):
    ValueError: --seeds 7 not in the spec; its seeds: 0, 1, 2
    """
    from fnmatch import fnmatchcase

    unmatched = [p for p in only if not any(fnmatchcase("/".join(r.condition), p) for r in runs)]
    if unmatched:
        conditions = sorted({"/".join(r.condition) for r in runs})
        raise ValueError(
            f"--only pattern(s) {unmatched} match no condition; the conditions: "
            + ", ".join(conditions)
        )
    known = sorted({r.seed for r in runs})
    missing = [s for s in seeds if s not in known]
    if missing:
        raise ValueError(
            f"--seeds {', '.join(map(str, missing))} not in the spec; its seeds: "
            + ", ".join(map(str, known))
        )
    return [
        r
        for r in runs
        if (not only or any(fnmatchcase("/".join(r.condition), p) for p in only))
        and (not seeds or r.seed in seeds)
    ]


def _run_in_pool(
    jobs_to_run: list[list[Run]], base: dict[str, Any], jobs: int, record: Any
) -> None:
    """Each job in one of ``jobs`` fresh processes; the outcomes as they come."""
    context = multiprocessing.get_context("spawn")
    left = sum(len(job) for job in jobs_to_run)
    with ProcessPoolExecutor(max_workers=jobs, mp_context=context) as pool:
        futures: set[Future[list[RunOutcome]]] = {
            pool.submit(run_stack, job, base) for job in jobs_to_run
        }
        while futures:
            finished, futures = wait(futures, return_when=FIRST_COMPLETED)
            for future in finished:
                try:
                    outcomes = future.result()
                except BrokenProcessPool:
                    raise RuntimeError(
                        "a sweep worker process died before its run could report (killed, out "
                        "of memory, or a script that starts a sweep outside an "
                        "`if __name__ == '__main__':` block, which every worker re-imports); "
                        "the finished runs are kept: run the sweep again to go on"
                    ) from None
                for outcome in outcomes:
                    left -= 1
                    record(outcome, left, jobs)


RunFiles = dict[str, bytes]
"""A run folder's files by relative path, as a Ray task sends them back."""

NOT_SENT = (LOCK, "checkpoint.pt")
"""What a task keeps on its node: its lock, and its checkpoint (shared only when asked)."""


def run_elsewhere(
    runs: Sequence[Run], base: dict[str, Any], checkpoints: str | None
) -> list[tuple[RunOutcome, RunFiles]]:
    """Train ``runs`` in a folder of this process's node (under ``checkpoints`` when given,
    a fresh temporary folder otherwise) and return each outcome with the run's files."""
    import dataclasses
    import shutil
    import tempfile

    work = Path(checkpoints) if checkpoints else Path(tempfile.mkdtemp(prefix="advice-gym-run-"))
    moved = [dataclasses.replace(run, folder=work / run.id) for run in runs]
    try:
        outcomes = run_stack(moved, base)
        sent = [
            {
                str(path.relative_to(run.folder)): path.read_bytes()
                for path in sorted(run.folder.rglob("*"))
                if path.is_file() and path.name not in NOT_SENT
            }
            if run.folder.exists()
            else {}
            for run in moved
        ]
    finally:
        if not checkpoints:
            shutil.rmtree(work, ignore_errors=True)
    return list(zip(outcomes, sent, strict=True))


def _write_back(run: Run, files: RunFiles) -> None:
    """Write a run's files, as a task sent them, into its folder under the driver's root."""
    for relative, content in files.items():
        path = run.folder / relative
        path.parent.mkdir(parents=True, exist_ok=True)
        path.write_bytes(content)


def _run_on_ray(
    jobs_to_run: list[list[Run]],
    base: dict[str, Any],
    address: str | None,
    record: Any,
    checkpoints: Path | None,
    retries: int,
) -> None:
    """Each job as a Ray task of one CPU, retried when its node is lost; the outcomes as they
    come, the runs' files written under the driver's root."""
    ray = require("ray", "ray", "The Ray backend of advice-gym sweep")
    if not ray.is_initialized():
        ray.init(address=address, include_dashboard=False, logging_level="ERROR")
    cpus = int(ray.cluster_resources().get("CPU", 1))
    task = ray.remote(num_cpus=1, max_retries=retries)(run_elsewhere)
    shared = str(checkpoints.resolve()) if checkpoints is not None else None
    pending = {task.remote(job, base, shared): job for job in jobs_to_run}
    left = sum(len(job) for job in jobs_to_run)
    while pending:
        finished, _ = ray.wait(list(pending), num_returns=1)
        job = pending.pop(finished[0])
        by_id = {run.id: run for run in job}
        for outcome, files in ray.get(finished[0]):
            if files:
                _write_back(by_id[outcome.run_id], files)
            left -= 1
            record(_driver_outcome(outcome, by_id[outcome.run_id]), left, cpus)


def _driver_outcome(outcome: RunOutcome, run: Run) -> RunOutcome:
    """``outcome`` with its ``error.log`` pointing into the driver's copy of the run."""
    if outcome.log is None:
        return outcome
    return RunOutcome(outcome.run_id, outcome.status, outcome.error, run.folder / outcome.log.name)


class _StepProgress:
    """One bar over the environment steps of every pending run, with tqdm's rate and time
    left; a thread reads each run's progress from its folder (its evaluations) every few
    seconds, whichever process trains it."""

    def __init__(self, runs: Sequence[Run], base: dict[str, Any], enabled: bool) -> None:
        import threading

        from tqdm import tqdm

        from advice_gym.algorithms import load_config

        self.totals = {
            run.folder: load_config(overrides=run.config_overrides(base)).total_steps
            for run in runs
        }
        self.start = {folder: _steps_done(folder) for folder in self.totals}
        self.bar = tqdm(
            total=sum(self.totals.values()) - sum(self.start.values()),
            unit="step",
            desc=f"sweep: {len(runs)} runs",
            disable=not enabled,
            dynamic_ncols=True,
            unit_scale=True,
        )
        self._failed = 0
        self._stop = threading.Event()
        self._lock = threading.Lock()
        self._thread = threading.Thread(target=self._poll, daemon=True)
        if enabled:
            self._thread.start()

    def _poll(self) -> None:
        while not self._stop.wait(3.0):
            self.refresh()

    def refresh(self, failed: int | None = None) -> None:
        """Read the runs' progress and redraw."""
        with self._lock:
            if failed is not None:
                self._failed = failed
            done = 0
            for folder, total in self.totals.items():
                now = total if (folder / DONE).exists() else min(total, _steps_done(folder))
                done += max(0, now - self.start[folder])
            self.bar.update(done - self.bar.n)
            finished = sum((folder / DONE).exists() for folder in self.totals)
            self.bar.set_postfix(finished=finished, failed=self._failed)

    def close(self) -> None:
        """Stop reading and close the bar."""
        self._stop.set()
        self.refresh()
        self.bar.close()


def _steps_done(folder: Path) -> int:
    """A run's steps so far, from its latest evaluation row (0 before its first)."""
    metrics = folder / "metrics.csv"
    try:
        lines = metrics.read_text().splitlines()
    except OSError:
        return 0
    if len(lines) < 2:
        return 0
    try:
        return int(float(lines[-1].split(",")[0]))
    except ValueError:
        return 0
