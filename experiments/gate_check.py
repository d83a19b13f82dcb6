"""The gate's decision at a run's final checkpoint: each actor's segments, their worth and its
interval, and which advisors the gate has closed.

    python experiments/gate_check.py runs/modern-walker2d-advice/lea-v/adversary/gate/seed*

For each run folder (its ``config.yaml`` and final ``checkpoint.pt``; published results keep
no checkpoints, so this reads the sweep's own folder) it restores the trainer and reads its
gate (`advice_gym.algorithms.gate.AdvisorGate`): for every advisor and for the student, the
worths of its last ``window`` segments, their mean, standard deviation and interval (mean -+
``z`` standard errors). An advisor is closed when both it and the student have
``min_segments`` segments and its upper end lies below the student's lower end; the table
gives that margin (the student's lower end less the advisor's upper end: positive means
closed). "gap / se" is the student's mean less the advisor's, in standard errors of that
difference (``sqrt(se_advisor**2 + se_student**2)``): what a test on the difference of the
means would weigh. The gate's rule, that the two intervals not overlap, asks for a gap of ``z
* (se_advisor + se_student)``: up to 1.41x the ``z`` standard errors of the difference that
such a test would ask for. Runs trained since the gate logged its inputs carry the same
numbers at every evaluation in ``metrics.csv`` (``gate_upper_*``, ``gate_lower_student``,
``gate_segments_*``). Prints one row per actor, as markdown.
"""

from __future__ import annotations

import argparse
from pathlib import Path

import numpy as np
import yaml

from adapters.cli import one_line_errors
from adapters.runs import library_for_config
from advice_gym.algorithms.gate import AdvisorGate, Worth
from advice_gym.algorithms.methods import read_config
from advice_gym.algorithms.trainer import Trainer
from advice_gym.guided_env import AGENT

HEADER = (
    "| run | step | actor | segments | mean | sd | interval | student's lower - upper | gap / se "
    "| state |\n"
    "|---|---|---|---|---|---|---|---|---|---|"
)


def restored_gate(folder: Path) -> tuple[AdvisorGate, int]:
    """The gate of the run in ``folder`` as its final checkpoint left it, and that step."""
    data = yaml.safe_load((folder / "config.yaml").read_text())  # what the trainer wrote
    config = read_config({**data, "out_dir": str(folder), "progress": False})
    trainer = Trainer(config, library_for_config(config))
    if trainer.gate is None:
        raise ValueError(f"{folder}: the run has no gate (advice.gate is not set)")
    trainer.restore()
    return trainer.gate, trainer.step


def gap_in_stderrs(student: Worth, advisor: Worth) -> float:
    """The student's mean worth less the advisor's, in standard errors of that difference.

    Examples:
        >>> round(gap_in_stderrs(Worth(2.0, 3.0, 50), Worth(-2.0, 4.0, 50)), 2)  # 4 / 5
        0.8
    """
    return (student.mean - advisor.mean) / float(np.hypot(student.stderr, advisor.stderr))


def rows(folder: Path, step: int, gate: AdvisorGate) -> list[str]:
    """The table's rows of one run: the advisors in the library's order, then the student."""
    z, enough = gate.config.z, gate.config.min_segments
    student = gate.worth(AGENT)
    is_open = gate.open_mask()
    lines = []
    for k, name in [*enumerate(gate.names), (AGENT, "student")]:
        values, worth = gate.recent(k), gate.worth(k)
        if worth is None:
            lines.append(f"| {folder} | {step} | {name} | {len(values)} | - | - | - | - | - | - |")
            continue
        low, high = worth.interval(z)
        if k == AGENT:
            margin, gap, state = "-", "-", "-"
        else:
            margin = "-" if student is None else f"{student.interval(z)[0] - high:.2f}"
            gap = "-" if student is None else f"{gap_in_stderrs(student, worth):.2f}"
            counted = worth.count >= enough and student is not None and student.count >= enough
            state = ("open" if is_open[k] else "closed") + ("" if counted else " (too few)")
        lines.append(
            f"| {folder} | {step} | {name} | {worth.count} | {worth.mean:.2f}"
            f" | {values.std(ddof=1):.2f} | [{low:.2f}, {high:.2f}] | {margin} | {gap} | {state} |"
        )
    return lines


def main(argv: list[str] | None = None) -> None:
    parser = argparse.ArgumentParser(prog=Path(__file__).name, description=__doc__.split("\n")[0])
    parser.add_argument("runs", nargs="+", type=Path, help="run folders (seed<N>)")
    args = parser.parse_args(argv)
    print(HEADER)
    for folder in args.runs:
        with one_line_errors(parser.prog):
            gate, step = restored_gate(folder)
        print("\n".join(rows(folder, step, gate)), flush=True)


if __name__ == "__main__":
    main()
