"""Copy a sweep's finished runs (their metrics, configurations and summaries, no checkpoints)
into a results folder, and write its report there.

    python experiments/publish.py runs/fig5-advisor-quality docs/results/fig5-advisor-quality

The copy is itself a sweep folder: ``advice-gym report`` reads it, and a sweep resumed on it
(``advice-gym sweep SPEC --out COPY``) skips the runs it holds and makes the others.
"""

from __future__ import annotations

import argparse
import shutil
from pathlib import Path

from adapters.cli import one_line_errors
from adapters.sweeps.report import write_report
from adapters.sweeps.runner import DONE

KEPT = ("metrics.csv", "config.json", "config.yaml", DONE)


def publish(sweep: Path, into: Path) -> int:
    """Copy the finished runs of ``sweep`` into ``into``; return how many.

    Raises:
        ValueError: ``sweep`` is not a sweep's folder (it has no ``spec.json``).
    """
    if not (sweep / "spec.json").is_file():
        raise ValueError(f"{sweep}: not a sweep's folder (it has no spec.json)")
    into.mkdir(parents=True, exist_ok=True)
    shutil.copy2(sweep / "spec.json", into / "spec.json")
    if (sweep / "spec-history.jsonl").exists():
        shutil.copy2(sweep / "spec-history.jsonl", into / "spec-history.jsonl")
    finished = 0
    for done in sorted(sweep.glob(f"*/*/*/seed*/{DONE}")):
        run = done.parent.relative_to(sweep)
        (into / run).mkdir(parents=True, exist_ok=True)
        for name in KEPT:
            if (done.parent / name).exists():
                shutil.copy2(done.parent / name, into / run / name)
        finished += 1
    write_report(into)
    return finished


def main(argv: list[str] | None = None) -> None:
    parser = argparse.ArgumentParser(prog=Path(__file__).name, description=__doc__.split("\n")[0])
    parser.add_argument("sweep", type=Path, help="the sweep's folder (runs/<spec name>)")
    parser.add_argument("into", type=Path, help="the results folder to copy it into")
    args = parser.parse_args(argv)
    with one_line_errors(parser.prog):
        finished = publish(args.sweep, args.into)
    print(f"{finished} finished runs of {args.sweep} copied to {args.into}, with its report")


if __name__ == "__main__":
    main()
