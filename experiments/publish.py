"""Copy a sweep's finished runs (their metrics, configurations and summaries, no checkpoints)
into a results folder, and write its report there.

    python experiments/publish.py runs/fig5-advisor-quality docs/results/fig5-advisor-quality

The copy is itself a sweep folder: ``advice-gym report`` reads it, and a sweep resumed on it
(``advice-gym sweep SPEC --out COPY``) skips the runs it holds and makes the others.
"""

from __future__ import annotations

import shutil
import sys
from pathlib import Path

from adapters.sweeps.report import write_report
from adapters.sweeps.runner import DONE

KEPT = ("metrics.csv", "config.json", "config.yaml", DONE)


def publish(sweep: Path, into: Path) -> int:
    """Copy the finished runs of ``sweep`` into ``into``; return how many."""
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


def main() -> None:
    if len(sys.argv) != 3:
        raise SystemExit("usage: python experiments/publish.py SWEEP_FOLDER RESULTS_FOLDER")
    sweep, into = Path(sys.argv[1]), Path(sys.argv[2])
    print(f"{publish(sweep, into)} finished runs of {sweep} copied to {into}, with its report")


if __name__ == "__main__":
    main()
