"""Metrics to CSV (one row per evaluation) and, when available, to TensorBoard."""

from __future__ import annotations

import csv
import warnings
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

import numpy as np

from advice_gym.guided_env import AGENT

__all__ = ["ActingShares", "MetricsLogger"]


class ActingShares:
    """Who acted on the training steps since the last evaluation: each advisor, and the
    student (``acted_<name>`` and ``acted_student`` of a metrics row).

    Args:
        names: the advisors' names, in the library's order.

    Examples:
        >>> shares = ActingShares(["expert"])
        >>> for actor in (0, AGENT, AGENT):
        ...     shares.count(actor)
        >>> shares.total, shares.columns()
        (3, {'acted_expert': 0.3333, 'acted_student': 0.6667})
        >>> shares.reset(); shares.total
        0
    """

    def __init__(self, names: Sequence[str]) -> None:
        self.names = [*names, "student"]
        self.counts = np.zeros(len(self.names), dtype=np.int64)

    def count(self, actor: int) -> None:
        """One step acted by advisor ``actor``, or by the student (`AGENT`)."""
        self.counts[-1 if actor == AGENT else actor] += 1  # the student's is the last slot

    @property
    def total(self) -> int:
        """The steps counted since the last `reset`."""
        return int(self.counts.sum())

    def columns(self) -> dict[str, float]:
        """Each actor's share of the steps counted, rounded to 4 places."""
        shares = self.counts / max(self.total, 1)
        return {
            f"acted_{name}": round(float(share), 4)
            for name, share in zip(self.names, shares, strict=True)
        }

    def reset(self) -> None:
        """Start a new window."""
        self.counts[:] = 0


class MetricsLogger:
    """Write evaluation rows to ``metrics.csv`` and scalars to TensorBoard.

    The CSV is rewritten from the rows held in memory, so that a resumed run (which restores
    its rows from the checkpoint) never shows rows from after the checkpoint twice.

    Args:
        out_dir: the run's folder.
        rows: rows restored from a checkpoint.
        tensorboard: also write TensorBoard event files under ``out_dir/tensorboard``.
        purge_step: on resume, TensorBoard events from this step on are discarded.
    """

    def __init__(
        self,
        out_dir: Path,
        rows: Sequence[Mapping[str, Any]] = (),
        *,
        tensorboard: bool = True,
        purge_step: int | None = None,
    ) -> None:
        self.path = out_dir / "metrics.csv"
        self.rows: list[dict[str, Any]] = [dict(r) for r in rows]
        self._writer: Any = None
        if tensorboard:
            try:
                from torch.utils.tensorboard import SummaryWriter
            except ImportError:  # pragma: no cover - depends on the installation
                warnings.warn(
                    "tensorboard is not installed (pip install 'advice-gym[train]'): "
                    "metrics go to CSV only",
                    stacklevel=2,
                )
            else:
                self._writer = SummaryWriter(str(out_dir / "tensorboard"), purge_step=purge_step)
        self._write_csv()

    def log(self, row: Mapping[str, Any]) -> None:
        """Append a row (it must have a ``step``) and flush both outputs."""
        self.rows.append(dict(row))
        self._write_csv()
        if self._writer is not None:
            for key, value in row.items():
                if key != "step" and isinstance(value, (int, float)):
                    self._writer.add_scalar(key, value, int(row["step"]))
            self._writer.flush()

    def _write_csv(self) -> None:
        if not self.rows:  # no evaluation yet: no file (nor one left from a later sitting)
            self.path.unlink(missing_ok=True)
            return
        columns: list[str] = []
        for row in self.rows:
            columns += [k for k in row if k not in columns]
        tmp = self.path.with_suffix(".csv.tmp")
        with tmp.open("w", newline="") as handle:
            writer = csv.DictWriter(handle, fieldnames=columns)
            writer.writeheader()
            writer.writerows(self.rows)
        tmp.replace(self.path)

    def close(self) -> None:
        """Close the TensorBoard writer."""
        if self._writer is not None:
            self._writer.close()
