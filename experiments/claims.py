"""The LEA paper's claims C1-C5, checked on the sweeps of Figs. 3-6.

    python experiments/claims.py docs/results > docs/results/claims.md

Each sweep folder (``fig3-beta``, ``fig4-random-advisors``, ``fig5-advisor-quality``,
``fig6-source-tasks`` under the given root) is read as ``advice-gym report`` reads it: a run's
final performance is the mean of its last ``last_evaluations`` evaluations. A comparison is an
interquartile mean (IQM) over seeds, or the median over seeds of the time to the spec's
threshold, with a 95% stratified-bootstrap interval (each condition's seeds resampled on their
own). A claim **held** when the whole interval is on its side, **did not hold** when the whole
interval is on the other side, and is **inconclusive** otherwise; a missing sweep is **not
run**.
"""

from __future__ import annotations

import sys
from collections.abc import Callable
from pathlib import Path

import numpy as np
from rliable.metrics import aggregate_iqm

from adapters.experiments.report import Condition, ema, load_conditions
from advice_gym.zoo import read_manifest

REPS = 5000
Stat = Callable[[dict[str, np.ndarray]], float]


class Sweep:
    """Final returns and times to threshold of one sweep's conditions, by label."""

    def __init__(self, root: Path) -> None:
        spec, conditions, self.missing = load_conditions(root)
        self.threshold = spec.threshold
        self.by_label: dict[str, Condition] = {
            f"{c.method}/{c.library}/{c.variant}": c for c in conditions
        }
        self.last = spec.last_evaluations

    def final(self, label: str) -> np.ndarray:
        return self.by_label[label].finals(self.last)

    def first(self, label: str, n: int = 3) -> np.ndarray:
        return np.array([r[:n].mean() for r in self.by_label[label].returns])

    def time_to(self, label: str) -> np.ndarray:
        cond = self.by_label[label]
        times = []
        for returns in cond.returns:
            hit = np.flatnonzero(ema(returns) >= (self.threshold or np.inf))
            times.append(cond.steps[hit[0]] if len(hit) else np.inf)
        return np.array(times, dtype=np.float64)


def interval(stat: Stat, samples: dict[str, np.ndarray]) -> tuple[float, float, float]:
    """``(estimate, low, high)``: the statistic and its 95% stratified-bootstrap interval."""
    rng = np.random.default_rng(0)
    draws = []
    for _ in range(REPS):
        resampled = {k: v[rng.integers(0, len(v), len(v))] for k, v in samples.items()}
        draws.append(stat(resampled))
    values = np.array(draws, dtype=np.float64)
    low, high = np.nanpercentile(values, [2.5, 97.5]) if np.isfinite(values).any() else (0, 0)
    return float(stat(samples)), float(low), float(high)


def verdict(low: float, high: float, bound: float = 0.0, *, strict: bool = True) -> str:
    """Whether ``statistic > bound`` (``>=`` unless ``strict``) held, given its interval."""
    if low > bound or (not strict and low >= bound):
        return "held"
    if high < bound:
        return "did not hold"
    return "inconclusive"


def iqm(x: np.ndarray) -> float:
    return float(aggregate_iqm(x[:, None]))


def median_time(x: np.ndarray) -> float:
    return float(np.median(x))


def _fmt(estimate: float, low: float, high: float) -> str:
    return f"{estimate:.2f} [{low:.2f}, {high:.2f}]"


def _time_gap(sweep: Sweep, faster: str, slower: str, *, strict: bool = True) -> tuple[str, str]:
    """``time(slower) - time(faster)`` in steps; positive when ``faster`` is sooner (or, not
    ``strict``, at least as soon)."""
    if faster not in sweep.by_label or slower not in sweep.by_label:
        return "-", "not run yet"
    a, b = sweep.time_to(faster), sweep.time_to(slower)
    if not np.isfinite(a).any() and not np.isfinite(b).any():
        return "neither reached the threshold", "inconclusive"
    steps = sweep.by_label[slower].steps
    cap = float(steps[-1] + (steps[-1] - steps[-2] if len(steps) > 1 else steps[-1]))

    def gap(s: dict[str, np.ndarray]) -> float:  # never: one evaluation after the run's end
        return median_time(np.minimum(s["b"], cap)) - median_time(np.minimum(s["a"], cap))

    est, low, high = interval(gap, {"a": a, "b": b})
    text = f"median {median_time(a):.0f} vs {median_time(b):.0f} steps"
    text += f" (inf: never, counted as {cap:.0f})"
    text += f"; gap {est:.0f} [{low:.0f}, {high:.0f}]"
    return text, verdict(low, high, strict=strict)


def best_advisor_return(files: list[str]) -> float:
    measured = {e["file"]: e["measured"]["target"]["return"] for e in read_manifest()}
    return max(measured[f"{name}.safetensors"] for name in files)


def claims(root: Path) -> list[tuple[str, str, str, str]]:
    """Rows ``(claim, comparison, estimate [95% CI], verdict)``."""
    rows: list[tuple[str, str, str, str]] = []
    sweeps = {}
    for name in ("fig3-beta", "fig4-random-advisors", "fig5-advisor-quality", "fig6-source-tasks"):
        folder = root / name
        sweeps[name] = Sweep(folder) if (folder / "spec.json").exists() else None

    def ratio_row(claim: str, sweep: Sweep, label: str, base: str, bound: float) -> None:
        if label not in sweep.by_label or base not in sweep.by_label:
            rows.append((claim, f"IQM {label} / IQM {base} > {bound}", "-", "not run yet"))
            return
        est, low, high = interval(
            lambda s: iqm(s["a"]) / iqm(s["b"]), {"a": sweep.final(label), "b": sweep.final(base)}
        )
        rows.append(
            (
                claim,
                f"IQM {label} / IQM {base} > {bound}",
                _fmt(est, low, high),
                verdict(low, high, bound),
            )
        )

    def diff_row(
        claim: str,
        text: str,
        stat: Stat,
        samples: Callable[..., dict[str, np.ndarray]],
        strict: bool = True,
    ) -> None:
        try:
            drawn = samples()
        except KeyError:
            rows.append((claim, text, "-", "not run yet"))
            return
        est, low, high = interval(stat, drawn)
        result = verdict(low, high, strict=strict)
        small = max(abs(est), abs(low), abs(high)) < 10  # a ratio's margin: two decimals
        shown = _fmt(est, low, high) if small else f"{est:.1f} [{low:.1f}, {high:.1f}]"
        rows.append((claim, text, shown, result))

    none = "none/no-advice/default"
    fig4 = sweeps["fig4-random-advisors"]
    if fig4 is None:
        rows += [("C1", "-", "-", "not run"), ("C2", "-", "-", "not run")]
    else:
        for k in (1, 2, 3):
            ratio_row("C1", fig4, f"lea-v/random-{k}/default", none, 0.9)
        diff_row(
            "C2",
            "loss from 1 to 3 random advisors, LEA-P's minus LEA-V's (IQM)",
            lambda s: (iqm(s["p1"]) - iqm(s["p3"])) - (iqm(s["v1"]) - iqm(s["v3"])),
            lambda: {
                "p1": fig4.final("lea-p/random-1/default"),
                "p3": fig4.final("lea-p/random-3/default"),
                "v1": fig4.final("lea-v/random-1/default"),
                "v3": fig4.final("lea-v/random-3/default"),
            },
        )
    fig5 = sweeps["fig5-advisor-quality"]
    if fig5 is None:
        rows.append(("C3", "-", "-", "not run"))
    else:
        diff_row(
            "C3",
            "weak advisor: IQM LEA-V - IQM DDPG >= 0",
            lambda s: iqm(s["a"]) - iqm(s["b"]),
            lambda: {"a": fig5.final("lea-v/weak/default"), "b": fig5.final(none)},
            strict=False,
        )
        diff_row(
            "C3",
            "weak advisor: IQM DDPG - IQM RPL > 0",
            lambda s: iqm(s["b"]) - iqm(s["a"]),
            lambda: {"a": fig5.final("rpl/weak/default"), "b": fig5.final(none)},
        )
        for method in ("lea-v", "lea-p", "rpl"):
            text, result = _time_gap(fig5, f"{method}/strong/default", none, strict=False)
            rows.append(
                (
                    "C3",
                    f"strong advisor: {method} at least as soon to {fig5.threshold:g} as DDPG",
                    text,
                    result,
                )
            )
    fig6 = sweeps["fig6-source-tasks"]
    if fig6 is None:
        rows.append(("C4", "-", "-", "not run"))
    else:
        libraries = {
            "one": ["td3-Walker2dSmallThigh"],
            "two": ["td3-Walker2dSmallThigh", "td3-Walker2dBigFoot"],
            "three": [
                "td3-Walker2dSmallThigh",
                "td3-Walker2dBigFoot",
                "td3-Walker2dGravityOneAndQuarter",
            ],
        }
        for library, files in libraries.items():
            text, result = _time_gap(fig6, f"lea-v/{library}/default", none)
            rows.append(
                ("C4", f"{library}: LEA-V sooner to {fig6.threshold:g} than DDPG", text, result)
            )
            best = best_advisor_return(files)

            def above(s: dict[str, np.ndarray], best: float = best) -> float:
                return iqm(s["a"]) - best

            def capped(s: dict[str, np.ndarray], best: float = best) -> float:
                return best - iqm(s["a"])

            diff_row(
                "C4",
                f"{library}: IQM LEA-V - best advisor's return on the target ({best:.0f})",
                above,
                lambda library=library: {"a": fig6.final(f"lea-v/{library}/default")},
            )
            diff_row(
                "C4",
                f"{library}: LEA-P capped by its advisors: {best:.0f} - IQM LEA-P",
                capped,
                lambda library=library: {"a": fig6.final(f"lea-p/{library}/default")},
            )
        for fewer, more in (("one", "two"), ("two", "three")):
            text, result = _time_gap(fig6, f"lea-v/{more}/default", f"lea-v/{fewer}/default")
            rows.append(
                ("C4", f"LEA-V with {more} advisors sooner than with {fewer}", text, result)
            )
        for library in libraries:
            diff_row(
                "C4 (A2T, for comparison)",
                f"{library}: IQM A2T - IQM DDPG",
                lambda s: iqm(s["a"]) - iqm(s["b"]),
                lambda library=library: {
                    "a": fig6.final(f"a2t/{library}/default"),
                    "b": fig6.final(none),
                },
            )
    fig3 = sweeps["fig3-beta"]
    if fig3 is None:
        rows.append(("C5", "-", "-", "not run"))
    else:
        base = "none/no-advice/beta=0"
        expert = best_advisor_return(["ddpg-finger-turn_hard-expert"])
        for beta in (100, 1000):
            label = f"lea-p/expert/beta={beta}"
            diff_row(
                "C5",
                f"beta={beta}: first 3 evaluations, IQM LEA-P - IQM DDPG",
                lambda s: iqm(s["a"]) - iqm(s["b"]),
                lambda label=label: {"a": fig3.first(label), "b": fig3.first(base)},
            )
            diff_row(
                "C5",
                f"beta={beta}: within 25% of the expert's {expert:.0f}: "
                "0.25 - abs(IQM / expert - 1)",
                lambda s: 0.25 - abs(iqm(s["a"]) / expert - 1.0),
                lambda label=label: {"a": fig3.final(label)},
            )
        for beta in (0, 1, 10):
            label = f"lea-p/expert/beta={beta}"
            diff_row(
                "C5",
                f"beta={beta}: like DDPG: 0.2 - abs(IQM LEA-P / IQM DDPG - 1)",
                lambda s: 0.2 - abs(iqm(s["a"]) / iqm(s["b"]) - 1.0),
                lambda label=label: {"a": fig3.final(label), "b": fig3.final(base)},
            )
    return rows


def critic_values(root: Path) -> list[tuple[str, str, float, float, float, float]]:
    """Per condition: ``(sweep, condition, q, final return, critic, actual)``, medians over seeds.

    ``q`` is the critic's mean ``Q_1(s, a)`` over the last update batch: a discounted value of
    replayed states, so its level depends on the task; compared across the methods of one
    sweep, a method whose values are far higher for the same returns overestimates more.
    ``critic`` and ``actual`` are the trainer's check of the critic at the last evaluations
    (``eval_value_critic``: its mean ``Q_1(s, mu(s))`` over the evaluated states;
    ``eval_value_actual``: the discounted returns collected from them); ``nan`` for runs made
    before the trainer logged them.
    """
    import csv

    def median_of(values: list[float]) -> float:
        return float(np.median(values)) if values else float("nan")

    rows = []
    for folder in sorted(p for p in root.iterdir() if (p / "spec.json").exists()):
        sweep = Sweep(folder)
        for label in sweep.by_label:
            q_values: list[float] = []
            checks: dict[str, list[float]] = {"eval_value_critic": [], "eval_value_actual": []}
            for metrics in sorted((folder / label).glob("seed*/metrics.csv")):
                with metrics.open() as handle:
                    evaluations = list(csv.DictReader(handle))
                last = [r for r in evaluations if r.get("q_mean")]
                if last:
                    q_values.append(float(last[-1]["q_mean"]))
                for column, found in checks.items():
                    tail = [float(r[column]) for r in evaluations if r.get(column)]
                    if tail:
                        found.append(float(np.mean(tail[-sweep.last :])))
            if q_values:
                final = float(np.median(sweep.final(label)))
                critic, actual = (median_of(v) for v in checks.values())
                rows.append((folder.name, label, float(np.median(q_values)), final, critic, actual))
    return rows


def main() -> None:
    root = Path(sys.argv[1] if len(sys.argv) > 1 else "docs/results")
    print("| claim | comparison | estimate [95% CI] | verdict |")
    print("|---|---|---|---|")
    for row in claims(root):
        print("| " + " | ".join(row) + " |")
    print()
    print(
        "| sweep | condition | critic's mean Q at the end | final return "
        "| Q at evaluated states | discounted return from them |"
    )
    print("|---|---|---|---|---|---|")
    for sweep, label, q, final, critic, actual in critic_values(root):
        checked = "| - | - |" if np.isnan(actual) else f"| {critic:.1f} | {actual:.1f} |"
        print(f"| {sweep} | {label} | {q:.1f} | {final:.1f} {checked}")


if __name__ == "__main__":
    main()
