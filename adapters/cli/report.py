"""``advice-gym report RUNS``: the statistics and plots of a sweep's folder."""

from __future__ import annotations

import argparse
from pathlib import Path
from typing import Any

__all__ = ["add_parser", "run"]


def add_parser(commands: Any) -> argparse.ArgumentParser:
    """Add the ``report`` command to ``commands`` (an argparse subparsers object)."""
    parser: argparse.ArgumentParser = commands.add_parser(
        "report", help="write a sweep's report.md, curves.png and usage.png"
    )
    parser.add_argument("runs", type=Path, help="the sweep's folder")
    parser.add_argument("--out", type=Path, help="where to write (default: the sweep's folder)")
    parser.add_argument("--reps", type=int, default=2000, help="bootstrap resamples")
    return parser


def run(args: argparse.Namespace) -> int:
    """Write the report and print where it went."""
    from adapters.experiments.report import write_report

    report = write_report(args.runs, args.out, reps=args.reps)
    print(f"report: {report}")
    print(f"plots:  {report.parent / 'curves.png'}, {report.parent / 'usage.png'}")
    return 0
