"""Verdicts on a sweep's pre-registered claims, judged from its finished runs.

Each claim of a spec (`Claim`) is judged by the function of its kind, over the seeds of the
runs that reached their last step. A verdict is one of:

* **held**: the whole 95% interval of the statistic is beyond its bound;
* **did not hold**: the whole interval is on the other side;
* **inconclusive**: the interval spans the bound, or an end of it sits so near the bound that
  the bootstrap's own resampling error decides: "held" and "did not hold" stand only when every
  one of `STREAMS` bootstrap streams (the report's and 4 more) gives them, and the estimate says
  how many did when they do not;
* **too few seeds**: a side has fewer seeds than the spec's ``min_seeds`` (5 by default); with 3
  seeds the IQM is the mean and an interval is about the range of the seeds;
* **not testable at this scale**: a claim against a fixed level (``above``, ``below``) when no
  run of the sweep comes within `TESTABLE_FRACTION` of the level, so the claim could not fail
  (``below``) or could not hold (``above``);
* **not reached**: a time-to-threshold claim whose threshold neither median reaches;
* **not run yet**: a side has no finished run.

With fewer seeds than ``min_seeds``, "not testable at this scale" and "not reached" stand only
once every seed the spec states has finished; before that a seed to come may reach the level
or move a median, and the verdict is "too few seeds". A time gap is strict: "sooner" needs the
whole interval of the gap above 0.
"""

from __future__ import annotations

import csv
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from pathlib import Path

import numpy as np
from numpy.typing import NDArray

from adapters.sweeps.spec import Claim, SweepSpec
from adapters.sweeps.statistics import BOOTSTRAP_SEED, bootstrap, iqm, time_to_threshold

__all__ = [
    "STREAMS",
    "TESTABLE_FRACTION",
    "VERDICT_HEADER",
    "Verdict",
    "judge",
    "judge_claims",
    "Scores",
]

TESTABLE_FRACTION = 0.8
"""A level claim is testable when some run of the sweep scores at least this share of it."""
STREAMS = 5
"""A held or did-not-hold verdict is judged again on this many bootstrap streams in all."""


@dataclass(frozen=True)
class Verdict:
    """One claim's row: what it compares, the estimate with its interval, and the verdict."""

    claim: Claim
    comparison: str
    estimate: str
    verdict: str
    seeds: str

    def cells(self) -> list[str]:
        """The row's cells: claim, comparison (with the claim's words), estimate, seeds,
        verdict, as `VERDICT_HEADER` names them."""
        said = f" ({self.claim.text})" if self.claim.text else ""
        return [self.claim.id, self.comparison + said, self.estimate, self.seeds, self.verdict]


VERDICT_HEADER = ("claim", "comparison", "estimate [95% CI]", "seeds", "verdict")
"""The columns of a table of verdicts (`Verdict.cells`)."""


class Scores:
    """The finished runs of a sweep: per condition, each seed's evaluation steps and returns."""

    def __init__(
        self,
        spec: SweepSpec,
        curves: dict[str, list[tuple[NDArray[np.float64], NDArray[np.float64]]]],
    ) -> None:
        self.spec = spec
        self.curves = curves

    @classmethod
    def load(cls, spec: SweepSpec, root: Path) -> Scores:
        """Read every finished run (its ``done.json`` exists) of ``spec`` under ``root``."""
        curves: dict[str, list[tuple[NDArray[np.float64], NDArray[np.float64]]]] = {}
        for run in spec.runs(root):
            metrics = run.folder / "metrics.csv"
            if not (run.folder / "done.json").exists() or not metrics.exists():
                continue
            with metrics.open() as handle:
                rows = [r for r in csv.DictReader(handle) if r.get("eval_return")]
            steps = np.array([float(r["step"]) for r in rows])
            returns = np.array([float(r["eval_return"]) for r in rows])
            curves.setdefault("/".join(run.condition), []).append((steps, returns))
        return cls(spec, curves)

    def seeds(self, label: str) -> int:
        """How many finished seeds the condition has."""
        return len(self.curves.get(label, []))

    def score(self, label: str, at_step: int | None = None) -> NDArray[np.float64]:
        """Each seed's score: the mean of its last ``last_evaluations`` evaluations (up to
        ``at_step``)."""
        last = self.spec.last_evaluations
        out = []
        for steps, returns in self.curves.get(label, []):
            kept = returns if at_step is None else returns[steps <= at_step]
            out.append(float(kept[-last:].mean()) if len(kept) else float("nan"))
        return np.array(out)

    def best_score(self, at_step: int | None = None) -> float:
        """The highest score of any run of the sweep."""
        scores = [self.score(label, at_step) for label in self.curves]
        return max((float(np.nanmax(s)) for s in scores if len(s)), default=-np.inf)

    def times(self, label: str) -> NDArray[np.float64]:
        """Each seed's time to the spec's threshold (``inf``: never)."""
        threshold = self.spec.threshold if self.spec.threshold is not None else np.inf
        return np.array(
            [time_to_threshold(steps, returns, threshold) for steps, returns in self.curves[label]]
        )

    def horizon(self, label: str) -> float:
        """One evaluation after the condition's last one: what "never" counts as."""
        steps = max((s for s, _ in self.curves[label]), key=len)
        gap = steps[-1] - steps[-2] if len(steps) > 1 else steps[-1]
        return float(steps[-1] + gap)


def _fmt(estimate: float, low: float, high: float) -> str:
    if max(abs(estimate), abs(low), abs(high)) < 10:
        return f"{estimate:.2f} [{low:.2f}, {high:.2f}]"
    return f"{estimate:.1f} [{low:.1f}, {high:.1f}]"


def _side(low: float, high: float, bound: float, above: bool = True) -> str:
    """Strict: the bound itself is on the claim's wrong side (a gap of 0 is not "sooner")."""
    if (low > bound) if above else (high < bound):
        return "held"
    if (high <= bound) if above else (low >= bound):
        return "did not hold"
    return "inconclusive"


def _at(claim: Claim) -> str:
    return f" at {claim.at_step} steps" if claim.at_step is not None else ""


def _ratio(claim: Claim, scores: Scores, reps: int, seed: int) -> tuple[str, str, str]:
    a, b = scores.score(claim.a, claim.at_step), scores.score(str(claim.b), claim.at_step)
    text = f"IQM {claim.a} / IQM {claim.b}{_at(claim)} > {claim.bound:g}"
    if iqm(b) <= 0:
        return text, "-", "inconclusive"
    est, low, high = bootstrap(lambda x, y: iqm(x) / iqm(y), [a, b], reps, seed)
    return text, _fmt(est, low, high), _side(low, high, claim.bound)


def _difference(claim: Claim, scores: Scores, reps: int, seed: int) -> tuple[str, str, str]:
    a, b = scores.score(claim.a, claim.at_step), scores.score(str(claim.b), claim.at_step)
    text = f"IQM {claim.a} - IQM {claim.b}{_at(claim)} > {claim.bound:g}"
    est, low, high = bootstrap(lambda x, y: iqm(x) - iqm(y), [a, b], reps, seed)
    return text, _fmt(est, low, high), _side(low, high, claim.bound)


def _level(claim: Claim, scores: Scores, reps: int, seed: int) -> tuple[str, str, str]:
    above = claim.kind == "above"
    a = scores.score(claim.a, claim.at_step)
    text = f"IQM {claim.a}{_at(claim)} {'>' if above else '<'} {claim.bound:g}"
    est, low, high = bootstrap(iqm, [a], reps, seed)
    best = scores.best_score(claim.at_step)
    if claim.bound > 0 and best < TESTABLE_FRACTION * claim.bound:
        note = f" (best run of the sweep {best:.0f})"
        return text + note, _fmt(est, low, high), "not testable at this scale"
    return text, _fmt(est, low, high), _side(low, high, claim.bound, above)


def _near(claim: Claim, scores: Scores, reps: int, seed: int) -> tuple[str, str, str]:
    a = scores.score(claim.a, claim.at_step)
    tol = claim.tolerance
    if claim.b is None:
        text = f"abs(IQM {claim.a}{_at(claim)} / {claim.bound:g} - 1) < {tol:g}"
        est, low, high = bootstrap(lambda x: abs(iqm(x) / claim.bound - 1), [a], reps, seed)
    else:
        b = scores.score(claim.b, claim.at_step)
        text = f"abs(IQM {claim.a} / IQM {claim.b}{_at(claim)} - 1) < {tol:g}"
        est, low, high = bootstrap(lambda x, y: abs(iqm(x) / iqm(y) - 1), [a, b], reps, seed)
    return text, _fmt(est, low, high), _side(low, high, tol, above=False)


def _sooner(claim: Claim, scores: Scores, reps: int, seed: int) -> tuple[str, str, str]:
    b = str(claim.b)
    threshold = scores.spec.threshold
    text = f"{claim.a} reaches {threshold:g} sooner than {b} (median steps; gap > {claim.bound:g})"
    if threshold is None:
        return text, "-", "inconclusive"
    fast, slow = scores.times(claim.a), scores.times(b)
    cap = max(scores.horizon(claim.a), scores.horizon(b))
    shown = f"median {np.median(fast):.0f} vs {np.median(slow):.0f}"
    if not np.isfinite(np.median(fast)) and not np.isfinite(np.median(slow)):
        return text, shown, "not reached"

    def gap(x: NDArray[np.float64], y: NDArray[np.float64]) -> float:  # never: one evaluation on
        return float(np.median(np.minimum(y, cap)) - np.median(np.minimum(x, cap)))

    est, low, high = bootstrap(gap, [fast, slow], reps, seed)
    shown += f" (inf counted as {cap:.0f}); gap {est:.0f} [{low:.0f}, {high:.0f}]"
    return text, shown, _side(low, high, claim.bound)


JUDGES: dict[str, Callable[[Claim, Scores, int, int], tuple[str, str, str]]] = {
    "ratio": _ratio,
    "difference": _difference,
    "above": _level,
    "below": _level,
    "near": _near,
    "sooner": _sooner,
}
"""One function per kind of claim, given the bootstrap's resamples and stream:
``(comparison, estimate [interval], verdict)``."""


def _across_streams(
    claim: Claim, scores: Scores, reps: int, estimate: str, verdict: str
) -> tuple[str, str]:
    """``(estimate, verdict)`` once the claim is judged on `STREAMS` bootstrap streams: the
    verdict stands if every stream gives it, and is "inconclusive" (the estimate saying how many
    streams gave it) if the bootstrap's resampling error moves an end of the interval across
    the bound."""
    others = [
        JUDGES[claim.kind](claim, scores, reps, BOOTSTRAP_SEED + k)[2] for k in range(1, STREAMS)
    ]
    agree = 1 + others.count(verdict)
    if agree == STREAMS:
        return estimate, verdict
    return f"{estimate} ({agree} of {STREAMS} bootstrap streams say {verdict})", "inconclusive"


def judge_claims(claims: Sequence[Claim], scores: Scores, reps: int = 2000) -> list[Verdict]:
    """Judge ``claims`` on ``scores``."""
    out = []
    for claim in claims:
        sides = [claim.a] + ([claim.b] if claim.b is not None else [])
        counts = [scores.seeds(side) for side in sides]
        seeds = " and ".join(str(n) for n in counts)
        if min(counts) == 0:
            text = f"{claim.kind}: {', '.join(sides)}"
            out.append(Verdict(claim, text, "-", "not run yet", seeds))
            continue
        comparison, estimate, verdict = JUDGES[claim.kind](claim, scores, reps, BOOTSTRAP_SEED)
        # Once every seed the spec states has finished, these are facts of the sweep whatever
        # its seeds; before, a seed still to come may reach the level or move a median.
        complete = min(counts) >= len(scores.spec.seeds)
        settled = ("not testable at this scale", "not reached") if complete else ()
        if min(counts) < scores.spec.min_seeds and verdict not in settled:
            verdict = "too few seeds"
            estimate += " (not a 95% CI: too few seeds)"
        elif verdict in ("held", "did not hold"):
            estimate, verdict = _across_streams(claim, scores, reps, estimate, verdict)
        out.append(Verdict(claim, comparison, estimate, verdict, seeds))
    return out


def judge(spec: SweepSpec, root: Path, reps: int = 2000) -> list[Verdict]:
    """Judge the claims ``spec`` pre-registered, on its finished runs under ``root``."""
    return judge_claims(spec.claims, Scores.load(spec, root), reps)
