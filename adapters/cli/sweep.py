"""``advice-gym sweep SPEC``: every run of a sweep spec, in parallel, resumably."""

from __future__ import annotations

import argparse
import os
import sys
from pathlib import Path
from typing import Any

__all__ = ["add_parser", "run", "seed_list"]


def add_parser(commands: Any) -> argparse.ArgumentParser:
    """Add the ``sweep`` command to ``commands`` (an argparse subparsers object)."""
    from adapters.cli.help import HelpFormatter

    parser: argparse.ArgumentParser = commands.add_parser(
        "sweep",
        help="run a sweep spec (methods x libraries x variants x seeds), resumably",
        description="Run every run of a sweep spec, resumably. A folder belongs to one spec: "
        "a rerun may add seeds or conditions, never change a run that exists, its score, "
        "threshold or claims. Every run is checked before the first one starts.",
        formatter_class=HelpFormatter,
    )
    parser.add_argument("spec", type=Path, help="the sweep's YAML spec")
    parser.add_argument("--out", type=Path, help="its folder (default: runs/<spec name>)")
    parser.add_argument(
        "--jobs", type=int, default=os.cpu_count() or 1, help="processes (one per core here)"
    )
    parser.add_argument(
        "--backend", choices=["local", "ray"], default="local", help="where the runs run"
    )
    parser.add_argument("--address", help="ray: the address of an existing cluster")
    parser.add_argument(
        "--checkpoints",
        type=Path,
        metavar="DIR",
        help="ray: a folder every node sees, where the tasks train and checkpoint their runs so "
        "that a retried task resumes; without it each task trains in a folder of its node and "
        "starts over when retried (the results come back to --out either way)",
    )
    parser.add_argument(
        "--retries",
        type=int,
        default=2,
        help="ray: how many times a task lost with its node runs again",
    )
    parser.add_argument(
        "--stack-seeds",
        type=int,
        default=1,
        metavar="S",
        help="train up to S seeds of a condition in one process, their networks stacked "
        "(every method; runs with max_episodes go alone)",
    )
    parser.add_argument(
        "--dry-run",
        action="store_true",
        help="check every run (configuration, task, advisor files, the folder's spec) and list "
        "them; run nothing",
    )
    parser.add_argument(
        "--only",
        action="append",
        metavar="PATTERN",
        help="train only the conditions matching this glob over method/library/variant, "
        "e.g. 'lea-v/strong/*' (repeatable); every run is still checked",
    )
    parser.add_argument(
        "--seeds",
        type=seed_list,
        metavar="LIST",
        help="train only these seeds of the spec now, e.g. '0,2' or '2-4' (with --only: the "
        "runs that match both); every run is still checked",
    )
    parser.add_argument("--quiet", action="store_true", help="no progress bar")
    return parser


def seed_list(text: str) -> list[int]:
    """The seeds of ``--seeds``: comma-separated numbers and ``a-b`` ranges, both ends in.

    >>> seed_list("0,2-4")
    [0, 2, 3, 4]
    >>> seed_list("3-1")
    Traceback (most recent call last):
    argparse.ArgumentTypeError: '3-1': a range runs from low to high, e.g. 1-3
    """
    seeds: list[int] = []
    for part in text.split(","):
        low, dash, high = part.strip().partition("-")
        try:
            first, last = int(low), int(high if dash else low)
        except ValueError:
            raise argparse.ArgumentTypeError(
                f"{text!r}: seeds are numbers and ranges, e.g. 0,2-4"
            ) from None
        if first > last:
            raise argparse.ArgumentTypeError(
                f"{part.strip()!r}: a range runs from low to high, e.g. 1-3"
            )
        seeds.extend(s for s in range(first, last + 1) if s not in seeds)
    return seeds


def run(args: argparse.Namespace) -> int:
    """Run the sweep; 1 when a run failed (each is listed with its log)."""
    from adapters.sweeps.runner import run_sweep
    from adapters.sweeps.spec import load_spec

    spec = load_spec(args.spec)
    root = args.out or Path("runs") / spec.name
    if args.jobs < 1:
        raise ValueError(f"--jobs must be at least 1, got {args.jobs}")
    if args.stack_seeds < 1:
        raise ValueError(f"--stack-seeds must be at least 1, got {args.stack_seeds}")
    if args.retries < 0:
        raise ValueError(f"--retries must be 0 or more, got {args.retries}")
    if args.backend != "ray" and args.checkpoints is not None:
        raise ValueError(
            "--checkpoints is for --backend ray (the local backend checkpoints in --out)"
        )
    if args.dry_run:
        from adapters.sweeps.checks import check_runs
        from adapters.sweeps.record import check_folder
        from adapters.sweeps.runner import DONE, select_runs

        runs = spec.runs(root)
        check_folder(spec, root, runs)
        check_runs(spec, runs)
        for r in select_runs(runs, args.only or (), args.seeds or ()):
            print(r.id + (" (done)" if (r.folder / DONE).exists() else ""))
        print(f"{len(runs)} runs under {root}, every one checked: none ran")
        return 0
    outcomes = run_sweep(
        spec,
        root,
        jobs=args.jobs,
        progress=not args.quiet,
        backend=args.backend,
        address=args.address,
        seeds_per_stack=args.stack_seeds,
        only=args.only or (),
        seeds=args.seeds or (),
        checkpoints=args.checkpoints,
        retries=args.retries,
    )
    failed = [o for o in outcomes if o.status == "failed"]
    done = sum(o.status == "done" for o in outcomes)
    skipped = sum(o.status == "skipped" for o in outcomes)
    busy = [o for o in outcomes if o.status == "busy"]
    elsewhere = f", {len(busy)} left to other processes" if busy else ""
    print(f"{root}: {done} runs finished now, {skipped} before{elsewhere}, {len(failed)} failed")
    for o in busy:
        print(f"  left {o.run_id}: {o.error}")
    for o in failed:
        print(f"  failed {o.run_id}: {o.error} (log: {o.log})", file=sys.stderr)
    return 1 if failed else 0
