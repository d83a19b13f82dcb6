"""Learning-curve helpers: smoothing and the PNG."""

from __future__ import annotations

import csv

import numpy as np
import pytest

pytest.importorskip("matplotlib")

from adapters.sweeps.curves import mean_curve, plot_curves
from adapters.sweeps.statistics import ema


def _csv(path, returns):
    with path.open("w", newline="") as handle:
        writer = csv.DictWriter(handle, fieldnames=["step", "eval_return"])
        writer.writeheader()
        for i, value in enumerate(returns):
            writer.writerow({"step": 1000 * (i + 1), "eval_return": value})
    return path


def test_the_curves_are_smoothed_by_an_ema_over_span_evaluations():
    values = np.array([0.0, 10.0, 10.0])
    alpha = 2 / 11
    np.testing.assert_allclose(
        ema(values, span=10), [0, 10 * alpha, 10 * alpha + (1 - alpha) * 10 * alpha]
    )


def test_mean_curve_and_png(tmp_path):
    a = _csv(tmp_path / "a.csv", [0, 100, 200])
    b = _csv(tmp_path / "b.csv", [100, 100, 100, 400])
    steps, mean, std = mean_curve([a, b], span=1)
    np.testing.assert_array_equal(steps, [1000, 2000, 3000])  # common length
    np.testing.assert_allclose(mean, [50, 100, 150])
    np.testing.assert_allclose(std, [50, 0, 50])
    png = plot_curves({"x": [a, b]}, tmp_path / "out" / "curves.png")
    assert png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
