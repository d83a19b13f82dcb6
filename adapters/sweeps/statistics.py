"""The statistics of every report and verdict: one EMA, one time to threshold, one bootstrap.

Scores are per seed; aggregates over seeds are rliable's (Agarwal et al. 2021): the
interquartile mean and stratified-bootstrap intervals, from a fixed resampling stream so that
a report is remade exactly. With 3 seeds the IQM trims nothing (it is the mean) and a single
condition's interval is the range of the seeds: verdicts need at least 5 seeds a side.
"""

from __future__ import annotations

import warnings
from collections.abc import Callable, Mapping, Sequence
from typing import Any

import numpy as np
from numpy.typing import NDArray

from adapters._optional import require

__all__ = [
    "BOOTSTRAP_SEED",
    "EMA_SPAN",
    "bootstrap",
    "ema",
    "interval_estimates",
    "iqm",
    "iqm_intervals",
    "probability_of_improvement",
    "time_to_threshold",
]

EMA_SPAN = 10
"""The smoothing of the curves: an exponential moving average over 10 evaluations."""
BOOTSTRAP_SEED = 0
"""The seed of every bootstrap resampling, so that a report is remade exactly."""


def ema(values: NDArray[np.float64], span: int = EMA_SPAN) -> NDArray[np.float64]:
    """Exponential moving average along the last axis, ``alpha = 2 / (span + 1)``.

    Examples:
        >>> ema(np.array([0.0, 10.0, 10.0]), span=3).round(2).tolist()
        [0.0, 5.0, 7.5]
    """
    alpha = 2.0 / (span + 1.0)
    out = np.empty_like(values, dtype=np.float64)
    out[..., 0] = values[..., 0]
    for i in range(1, values.shape[-1]):
        out[..., i] = alpha * values[..., i] + (1 - alpha) * out[..., i - 1]
    return out


def time_to_threshold(
    steps: NDArray[np.float64], returns: NDArray[np.float64], threshold: float
) -> float:
    """The first step where the smoothed return (`ema`) reaches ``threshold``; ``inf`` if never.

    Examples:
        >>> steps = np.array([10.0, 20.0, 30.0])
        >>> time_to_threshold(steps, np.array([0.0, 100.0, 100.0]), 30.0)  # EMA 0, 18, 33
        30.0
        >>> time_to_threshold(steps, np.array([0.0, 1.0, 2.0]), 30.0)
        inf
    """
    hit = np.flatnonzero(ema(returns) >= threshold)
    return float(steps[hit[0]]) if len(hit) else float("inf")


def iqm(scores: NDArray[np.float64]) -> float:
    """rliable's interquartile mean of one condition's per-seed scores.

    Examples:
        >>> iqm(np.array([1.0, 2.0, 3.0, 4.0, 100.0]))
        3.0
    """
    metrics = require("rliable.metrics", "experiments", "The interquartile mean")
    return float(metrics.aggregate_iqm(np.asarray(scores, dtype=np.float64)[:, None]))


def iqm_intervals(
    scores: Mapping[str, NDArray[np.float64]], reps: int = 2000
) -> dict[str, tuple[float, float, float]]:
    """``(IQM, low, high)`` of each condition's per-seed scores: rliable's interquartile mean
    and its stratified-bootstrap 95% interval.

    Each condition is resampled from the stream's start on its own, so its interval depends
    on its scores alone: it does not move when other conditions gain runs, and it equals the
    interval the claims tool computes for the same scores.

    Examples:
        >>> out = iqm_intervals({"a": np.array([1.0, 2.0, 3.0, 4.0, 100.0])}, reps=200)
        >>> out["a"][0], out["a"][1] <= 3.0 <= out["a"][2]
        (3.0, True)
        >>> more = iqm_intervals({"b": np.arange(7.0), "a": np.array([1.0, 2.0, 3.0, 4.0, 100.0])},
        ...                      reps=200)
        >>> more["a"] == out["a"]
        True
    """
    return {k: bootstrap(iqm, [np.asarray(v, dtype=np.float64)], reps) for k, v in scores.items()}


def probability_of_improvement(
    a: NDArray[np.float64], b: NDArray[np.float64], reps: int = 2000
) -> tuple[float, float, float]:
    """``(P(a > b), low, high)``: rliable's probability that a run of ``a`` scores above one
    of ``b``, with its stratified-bootstrap 95% interval.

    Examples:
        >>> p, low, high = probability_of_improvement(np.arange(5.0) + 10, np.arange(5.0))
        >>> p
        1.0
    """
    metrics = require("rliable.metrics", "experiments", "The probability of improvement")
    pair = {"pair": (np.asarray(a, np.float64)[:, None], np.asarray(b, np.float64)[:, None])}
    estimate, interval = interval_estimates(pair, metrics.probability_of_improvement, reps)
    return float(estimate["pair"]), float(interval["pair"][0, 0]), float(interval["pair"][1, 0])


def interval_estimates(
    scores: Any, func: Any, reps: int = 2000, seed: int = BOOTSTRAP_SEED
) -> tuple[Any, Any]:
    """rliable's ``get_interval_estimates``: point estimates and stratified-bootstrap 95%
    intervals, from a fixed resampling stream (``seed``), so that a report is remade exactly.

    rliable's stratified bootstraps draw their resamples from numpy's global stream whatever
    ``random_state`` says, so that stream is seeded for the call and then put back as it was.
    """
    rly = require("rliable.library", "experiments", "Bootstrap confidence intervals")
    caller_stream = np.random.get_state()
    np.random.seed(seed)
    try:
        with warnings.catch_warnings():
            # rliable hands its RandomState to arch, which now asks for it under another name
            warnings.filterwarnings("ignore", "random_state is deprecated", FutureWarning)
            return rly.get_interval_estimates(
                scores, func, reps=reps, random_state=np.random.RandomState(seed)
            )
    finally:
        np.random.set_state(caller_stream)


def bootstrap(
    stat: Callable[..., float],
    samples: Sequence[NDArray[np.float64]],
    reps: int = 2000,
    seed: int = BOOTSTRAP_SEED,
) -> tuple[float, float, float]:
    """``(estimate, low, high)``: a statistic of one or more conditions' per-seed scores and its
    95% stratified-bootstrap interval (rliable: each condition's seeds resampled on their own),
    from the resampling stream ``seed``.

    Examples:
        >>> a, b = np.array([10.0, 11.0, 12.0, 13.0, 14.0]), np.array([5.0, 6.0, 5.5, 6.5, 6.0])
        >>> est, low, high = bootstrap(lambda x, y: iqm(x) / iqm(y), [a, b], reps=500)
        >>> round(est, 2), low < est < high
        (2.06, True)
    """

    def wrapped(*matrices: NDArray[np.float64]) -> NDArray[np.float64]:
        return np.array([stat(*(m[:, 0] for m in matrices))])

    columns = tuple(np.asarray(s, dtype=np.float64)[:, None] for s in samples)
    estimates, intervals = interval_estimates({"s": columns}, wrapped, reps, seed)
    return float(estimates["s"][0]), float(intervals["s"][0, 0]), float(intervals["s"][1, 0])
