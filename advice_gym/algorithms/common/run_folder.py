"""The files of one training run's folder, and what each says about the run.

A run's folder holds ``config.yaml`` (the resolved configuration), ``metrics.csv``, the
checkpoint ``checkpoint.pt``, the student as a native advisor file, and, once the run reached
its ``total_steps``, the done record ``done.json``: its steps, returns and seconds. The trainer
reads and writes them only through `RunFolder`.
"""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

from advice_gym.algorithms.common.checkpoint import load_checkpoint
from advice_gym.files import atomic_write

__all__ = ["DONE_FILE", "DONE_KEYS", "RunFolder"]

DONE_FILE = "done.json"
"""Written in a run's folder when it reaches ``total_steps``: its steps and final returns."""

DONE_KEYS = (
    "total_steps",
    "steps",
    "final_return",
    "best_return",
    "train_seconds",
    "cpu_seconds",
)
"""The fields of a done record, in the order they are written."""


class RunFolder:
    """The folder of one run: where each of its files lies, and reading and writing them.

    Args:
        path: the run's ``out_dir``.

    Examples:
        >>> import tempfile
        >>> folder = RunFolder(Path(tempfile.mkdtemp()) / "run")
        >>> folder.done_record() is None  # nothing finished there yet
        True
        >>> folder.write_done(dict(total_steps=100, steps=100, final_return=-1.5,
        ...                        best_return=-1.0, train_seconds=2.0, cpu_seconds=1.9))
        >>> folder.done_record()["final_return"]
        -1.5
        >>> folder.clear_done(); folder.done_record() is None
        True
        >>> folder.what_was_kept(step=40, checkpoint_every=1000)  # doctest: +ELLIPSIS
        'interrupted at step 40; no checkpoint yet (the first comes after step 1000): ...'
    """

    def __init__(self, path: Path) -> None:
        self.path = Path(path)
        self.checkpoint = self.path / "checkpoint.pt"
        self.config_file = self.path / "config.yaml"
        self.done_file = self.path / DONE_FILE
        self.metrics_csv = self.path / "metrics.csv"
        self.student_file = self.path / "student.safetensors"
        self.best_student_file = self.path / "student_best.safetensors"

    def write_config(self, config: dict[str, Any]) -> None:
        """``config.yaml``: the resolved configuration (as dumped to JSON types)."""
        import yaml

        atomic_write(self.config_file, yaml.safe_dump(config, sort_keys=False).encode())

    def done_record(self) -> dict[str, Any] | None:
        """The done record, or ``None`` when the run has none (or one this version cannot
        read: then the checkpoint decides)."""
        if not self.done_file.exists():
            return None
        try:
            record = json.loads(self.done_file.read_text())
            int(record["total_steps"])
        except (OSError, ValueError, KeyError, TypeError):
            return None
        return dict(record)

    def write_done(self, record: dict[str, Any]) -> None:
        """Write the done record: the fields of `DONE_KEYS`, from ``record``."""
        fields = {key: record[key] for key in DONE_KEYS}
        atomic_write(self.done_file, (json.dumps(fields, indent=2) + "\n").encode())

    def clear_done(self) -> None:
        """Remove the done record: the run trains again (longer, or from a checkpoint)."""
        self.done_file.unlink(missing_ok=True)

    def what_was_kept(self, step: int, checkpoint_every: int) -> str:
        """What the folder holds after the run was interrupted at ``step``: one line for the
        user, saying whether the same command resumes."""
        where = f"interrupted at step {step}"
        if self.checkpoint.exists():
            kept = int(load_checkpoint(self.checkpoint)["counters"]["step"])
            return (
                f"{where}; kept {self.checkpoint} (step {kept}) and the metrics up to it: "
                "the same command resumes from there"
            )
        return (
            f"{where}; no checkpoint yet (the first comes after step {checkpoint_every}): "
            f"{self.path} keeps only config.yaml"
            + (", metrics.csv" if self.metrics_csv.exists() else "")
        )
