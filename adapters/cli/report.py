"""``advice-gym report RUNS``: the statistics and plots of a sweep's folder, or of one run."""

from __future__ import annotations

import argparse
from pathlib import Path
from typing import Any

__all__ = ["add_parser", "run"]


def add_parser(commands: Any) -> argparse.ArgumentParser:
    """Add the ``report`` command to ``commands`` (an argparse subparsers object)."""
    from adapters.cli.help import HelpFormatter

    parser: argparse.ArgumentParser = commands.add_parser(
        "report",
        help="write the report.md, curves.png and usage.png of a sweep or of one run",
        formatter_class=HelpFormatter,
    )
    parser.add_argument(
        "runs", type=Path, help="a sweep's folder (it holds spec.json) or one run's (metrics.csv)"
    )
    parser.add_argument("--out", type=Path, help="where to write (default: the folder itself)")
    parser.add_argument("--reps", type=int, default=2000, help="bootstrap resamples")
    return parser


def run(args: argparse.Namespace) -> int:
    """Write the report and print where it went."""
    from adapters.sweeps.report import write_report, write_run_report

    if args.reps < 1:
        raise ValueError(f"--reps must be at least 1 (bootstrap resamples), got {args.reps}")
    folder: Path = args.runs
    if not folder.is_dir():
        raise ValueError(f"{folder}: no such folder (give a sweep's folder or a run's)")
    if (folder / "spec.json").exists():
        report = write_report(folder, args.out, reps=args.reps)
    elif (folder / "metrics.csv").exists():
        report = write_run_report(folder, args.out)
    else:
        raise ValueError(
            f"{folder}: neither a sweep's folder (spec.json) nor a run's with evaluations "
            "(metrics.csv)"
        )
    print(f"report: {report}")
    print(f"plots:  {report.parent / 'curves.png'}, {report.parent / 'usage.png'}")
    return 0
