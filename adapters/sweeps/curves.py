"""Learning curves from ``metrics.csv`` files: mean over seeds of the smoothed return (`ema`)."""

from __future__ import annotations

import csv
from collections.abc import Mapping, Sequence
from pathlib import Path

import numpy as np
from numpy.typing import NDArray

from adapters.sweeps.statistics import ema

__all__ = ["read_curve", "mean_curve", "plot_curves"]


def read_curve(path: str | Path, column: str = "eval_return") -> tuple[NDArray, NDArray]:
    """``(steps, values)`` of one column of a ``metrics.csv``."""
    with Path(path).open() as handle:
        rows = list(csv.DictReader(handle))
    if not rows:
        raise ValueError(f"{path}: no evaluation rows")
    return (np.array([float(r["step"]) for r in rows]), np.array([float(r[column]) for r in rows]))


def mean_curve(paths: Sequence[str | Path], span: int = 10) -> tuple[NDArray, NDArray, NDArray]:
    """Steps, mean and standard deviation over runs of the smoothed evaluation return."""
    curves = [read_curve(p) for p in paths]
    n = min(len(s) for s, _ in curves)
    steps = curves[0][0][:n]
    values = np.stack([ema(v[:n].astype(np.float64), span) for _, v in curves])
    return steps, values.mean(axis=0), values.std(axis=0)


def plot_curves(
    runs: Mapping[str, Sequence[str | Path]],
    out_png: str | Path,
    *,
    title: str = "",
    span: int = 10,
) -> Path:
    """Plot one mean curve (with a +-1 std band) per label to a PNG."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    figure, axes = plt.subplots(figsize=(7, 4.5))
    for label, paths in runs.items():
        steps, mean, std = mean_curve(paths, span)
        axes.plot(steps, mean, label=f"{label} ({len(paths)} seed{'s' if len(paths) > 1 else ''})")
        if len(paths) > 1:
            axes.fill_between(steps, mean - std, mean + std, alpha=0.2)
    axes.set_xlabel("environment steps")
    axes.set_ylabel(f"evaluation return (EMA over {span} evaluations)")
    axes.set_title(title)
    axes.grid(alpha=0.3)
    axes.legend()
    figure.tight_layout()
    out = Path(out_png)
    out.parent.mkdir(parents=True, exist_ok=True)
    figure.savefig(out, dpi=120)
    plt.close(figure)
    return out
