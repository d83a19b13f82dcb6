"""The report of a sweep: honest statistics over seeds, learning curves, advisor usage.

Per condition (method, library, variant), the final performance of a run is the mean of its
last ``last_evaluations`` evaluations (never the best one). Across seeds: the interquartile
mean with a stratified-bootstrap 95% confidence interval, the probability of improvement over
DDPG/TD3 without advice (the ``none`` method of the same variant, or its only condition), the
time to a threshold, and the IQM normalised by that baseline's; all from rliable (Agarwal et
al. 2021). Curves are smoothed as in the LEA paper, an exponential moving average over 10
evaluations.
"""

from __future__ import annotations

import csv
import itertools
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import NDArray

from adapters._optional import require
from adapters.sweeps.record import recorded_spec
from adapters.sweeps.spec import NO_LIBRARY, Run, SweepSpec
from adapters.sweeps.statistics import (
    EMA_SPAN,
    ema,
    interval_estimates,
    iqm_intervals,
    probability_of_improvement,
    time_to_threshold,
)

__all__ = [
    "Condition",
    "ema",
    "interval_estimates",
    "load_conditions",
    "seed_ranges",
    "write_report",
    "write_run_report",
]


@dataclass
class Condition:
    """The seeds of one ``(method, library, variant)``: their evaluations and who acted."""

    method: str
    library: str
    variant: str
    steps: NDArray[np.float64] = field(default_factory=lambda: np.zeros(0))
    returns: list[NDArray[np.float64]] = field(default_factory=list)  # one array per seed
    usage: list[dict[str, NDArray[np.float64]]] = field(default_factory=list)
    gated: list[dict[str, NDArray[np.float64]]] = field(default_factory=list)  # the gate's
    checks: list[dict[str, NDArray[np.float64]]] = field(default_factory=list)  # `CHECKS`

    @property
    def label(self) -> str:
        """``method`` (and ``/variant`` when the sweep has several)."""
        return self.method if self.variant == "default" else f"{self.method}/{self.variant}"

    def finals(self, last: int) -> NDArray[np.float64]:
        """Each seed's final performance: the mean of its last ``last`` evaluations."""
        return np.array([r[-last:].mean() for r in self.returns])

    def check_finals(self, column: str, last: int) -> NDArray[np.float64]:
        """Each seed's mean of its last ``last`` logged values of ``column`` (one of `CHECKS`),
        for the seeds that logged it."""
        tails = [s[column][np.isfinite(s[column])][-last:] for s in self.checks if column in s]
        return np.array([t.mean() for t in tails if t.size], dtype=np.float64)

    def critic_ratios(self, last: int) -> NDArray[np.float64]:
        """Each seed's critic check as one ratio: its mean critic value over its last ``last``
        evaluations that logged the check, over the mean discounted return collected there
        (seeds whose collected return is not positive are left out: their ratio reads
        backwards)."""
        ratios = []
        for seed in self.checks:
            if CRITIC not in seed or ACTUAL not in seed:
                continue
            logged = np.isfinite(seed[CRITIC]) & np.isfinite(seed[ACTUAL])
            critic, actual = seed[CRITIC][logged][-last:], seed[ACTUAL][logged][-last:]
            if actual.size and actual.mean() > 0:
                ratios.append(critic.mean() / actual.mean())
        return np.array(ratios, dtype=np.float64)

    def aligned(self) -> NDArray[np.float64]:
        """``(seeds, evaluations)``, cut to the evaluations every seed has."""
        n = min(len(r) for r in self.returns)
        return np.stack([r[:n] for r in self.returns])


def _read_metrics(path: Path) -> dict[str, NDArray[np.float64]]:
    with path.open() as handle:
        rows = list(csv.DictReader(handle))
    columns = dict.fromkeys(key for row in rows for key in row)  # the file's order, always
    return {
        key: np.array([float(row.get(key) or "nan") for row in rows], dtype=np.float64)
        for key in columns
        if key in ("step", "eval_return", *CHECKS) or key.startswith(("acted_", "gated_"))
    }


def load_conditions(
    root: Path,
) -> tuple[SweepSpec, list[Condition], list[tuple[Run, int | None]]]:
    """The sweep's spec, its conditions with their finished runs, and the runs not finished.

    A run counts once it has finished (its ``done.json`` exists), as for the verdicts: a run
    still training would put its evaluations so far beside other runs' last ones. Each run
    not finished comes with the last step it evaluated (``None``: no evaluation yet).
    """
    spec = recorded_spec(root)  # spelled as today, whichever version recorded it
    if spec is None:
        raise FileNotFoundError(f"{root}: no spec.json (not a folder written by advice-gym sweep)")
    conditions: dict[tuple[str, str, str], Condition] = {}
    unfinished: list[tuple[Run, int | None]] = []
    for run in spec.runs(root):
        metrics = run.folder / "metrics.csv"
        data = _read_metrics(metrics) if metrics.exists() else {}
        evaluated = len(data.get("eval_return", ())) > 0
        if not (run.folder / "done.json").exists() or not evaluated:
            unfinished.append((run, int(data["step"][-1]) if evaluated else None))
            continue
        cond = conditions.setdefault(run.condition, Condition(*run.condition))
        if len(data["step"]) > len(cond.steps):
            cond.steps = data["step"]
        cond.returns.append(data["eval_return"])
        cond.usage.append(
            {k[len("acted_") :]: v for k, v in data.items() if k.startswith("acted_")}
        )
        cond.gated.append(
            {k[len("gated_") :]: v for k, v in data.items() if k.startswith("gated_")}
        )
        cond.checks.append({k: v for k, v in data.items() if k in CHECKS})
    return spec, list(conditions.values()), unfinished


def _unfinished_lines(unfinished: list[tuple[Run, int | None]]) -> list[str]:
    """The report's lines on the runs not in it: those evaluated so far, each with its last
    step, then those with no evaluation yet, by condition."""
    lines: list[str] = []
    training = [f"{run.id} (at step {step})" for run, step in unfinished if step is not None]
    if training:
        lines += [
            "",
            f"Runs not finished ({len(training)}), in no table or plot here: "
            + ", ".join(training),
        ]
    waiting: dict[str, list[int]] = {}
    for run, step in unfinished:
        if step is None:
            waiting.setdefault("/".join(run.condition), []).append(run.seed)
    if waiting:
        count = sum(len(seeds) for seeds in waiting.values())
        lines += [
            "",
            f"Runs with no evaluation yet ({count}), by condition: "
            + "; ".join(
                f"{cond} (seed{'s' if len(seeds) > 1 else ''} {seed_ranges(seeds)})"
                for cond, seeds in waiting.items()
            ),
        ]
    return lines


def seed_ranges(seeds: list[int]) -> str:
    """``seeds`` as sorted numbers and ranges of three or more.

    >>> seed_ranges([4, 0, 1, 2, 6, 7])
    '0-2, 4, 6, 7'
    """
    ordered, parts = sorted(set(seeds)), []
    start = 0
    for i in range(1, len(ordered) + 1):
        if i == len(ordered) or ordered[i] != ordered[i - 1] + 1:
            block = ordered[start:i]
            parts += [f"{block[0]}-{block[-1]}"] if len(block) >= 3 else [str(s) for s in block]
            start = i
    return ", ".join(parts)


def _time_to(threshold: float, cond: Condition) -> float:
    """Median over seeds of the first step where the smoothed return reaches ``threshold``."""
    return float(np.median([time_to_threshold(cond.steps, r, threshold) for r in cond.returns]))


def write_report(root: Path, out: Path | None = None, *, reps: int = 2000) -> Path:
    """Write ``report.md``, ``curves.png`` and ``usage.png`` for the sweep in ``root``.

    Returns:
        The report's path.
    """
    require("rliable.metrics", "experiments", "The sweep report")
    out = out or root
    out.mkdir(parents=True, exist_ok=True)
    spec, conditions, unfinished = load_conditions(root)
    if not conditions:
        raise ValueError(f"{root}: no run has finished yet")
    last = spec.last_evaluations
    iqms = iqm_intervals({c.label + f" [{c.library}]": c.finals(last) for c in conditions}, reps)
    from advice_gym.algorithms.methods import method_named

    baselines = {c.variant: c for c in conditions if method_named(c.method).is_baseline}
    only_baseline = next(iter(baselines.values())) if len(baselines) == 1 else None
    lines = [
        f"# {spec.name}",
        "",
        f"Final performance: the mean of each run's last {last} evaluations (the student alone);",
        "IQM over seeds with a stratified-bootstrap 95% CI (rliable); P(> none): the probability",
        "of improvement over the method `none` (no advice) of the same variant (or the only",
        "`none` condition when the sweep runs it in one variant), with its CI.",
        "",
        TABLE_START,
        "| method | library | seeds | final, mean ± std | IQM [95% CI] | IQM / none | P(> none) |"
        + (" time to threshold |" if spec.threshold is not None else ""),
        "|---|---|---|---|---|---|---|" + ("---|" if spec.threshold is not None else ""),
    ]
    for cond in conditions:
        key = cond.label + f" [{cond.library}]"
        finals = cond.finals(last)
        estimate, low, high = iqms[key]
        base = baselines.get(cond.variant, only_baseline)
        ratio, improvement = "-", "-"
        if base is not None and base is not cond:
            base_key = base.label + f" [{base.library}]"
            base_iqm = iqms[base_key][0]
            if base_iqm > 0:  # a ratio of negative returns would read backwards
                ratio = f"{estimate / base_iqm:.2f}"
            p, p_low, p_high = probability_of_improvement(finals, base.finals(last), reps)
            improvement = f"{p:.2f} [{p_low:.2f}, {p_high:.2f}]"
        few = "†" if len(finals) < spec.min_seeds else ""
        row = (
            f"| {cond.label} | {cond.library} | {len(finals)}{few} | {finals.mean():.1f} ± "
            f"{finals.std():.1f} | {estimate:.1f} [{low:.1f}, {high:.1f}] | "
            f"{ratio} | {improvement} |"
        )
        if spec.threshold is not None:
            row += f" {_time_to(spec.threshold, cond):.0f} |"
        lines.append(row)
    lines.append(TABLE_END)
    if any(len(c.returns) < spec.min_seeds for c in conditions):
        lines += [
            "",
            f"† Fewer than {spec.min_seeds} seeds: the bracket is not a 95% CI. With 3 seeds "
            "the IQM trims nothing (it is the mean) and its interval is the range of the seeds.",
        ]
    if spec.threshold is not None:
        lines += [
            "",
            f"Time to threshold: the median over seeds of the first evaluation step where the "
            f"smoothed return reaches {spec.threshold:g} (inf: never).",
        ]
    lines += _claims_table(spec, root, reps)
    lines += _checks_table(conditions, last, spec.min_seeds, reps)
    lines += _unfinished_lines(unfinished)
    lines += ["", "![learning curves](curves.png)", "", "![who acted](usage.png)", ""]
    _plot_curves(conditions, out / "curves.png", reps)
    _plot_usage(conditions, out / "usage.png")
    report = out / "report.md"
    report.write_text("\n".join(lines))
    return report


def _claims_table(spec: SweepSpec, root: Path, reps: int) -> list[str]:
    """The verdicts on the claims ``spec`` states, judged on its finished runs (none if it
    states none)."""
    if not spec.claims:
        return []
    from adapters.sweeps.verdicts import STREAMS, VERDICT_HEADER, judge

    lines = [
        "",
        f"The spec's claims, stated before its runs, judged on the finished runs "
        f"(adapters.sweeps.verdicts: a verdict needs {spec.min_seeds} seeds a side and the "
        f"whole 95% interval beyond the bound, on each of {STREAMS} bootstrap streams):",
        "",
        CLAIMS_START,
        "| " + " | ".join(VERDICT_HEADER) + " |",
        "|---" * len(VERDICT_HEADER) + "|",
    ]
    lines += ["| " + " | ".join(v.cells()) + " |" for v in judge(spec, root, reps)]
    return [*lines, CLAIMS_END]


def _checks_table(conditions: list[Condition], last: int, min_seeds: int, reps: int) -> list[str]:
    """The guided policy's final performance and the critic check, per condition, labelled.

    The guided policy is the student with its advisors kept at test time (the method's own
    choice among their actions and the student's; JSRL: the guide for its current horizon,
    then the student); the critic check is the critic's mean ``Q_1(s, mu(s))`` over the
    evaluated states beside the discounted return collected from them. Both are each seed's
    mean over its last ``last`` evaluations that logged them; the critic's columns are
    medians over seeds and their ratio, then the median and range of each seed's own ratio
    (`Condition.critic_ratios`): the ratio of medians pairs one seed's value with another
    seed's return.
    """
    guided = {c.label + f" [{c.library}]": c.check_finals(GUIDED, last) for c in conditions}
    guided = {k: v for k, v in guided.items() if v.size}
    critics = [c for c in conditions if c.check_finals(CRITIC, last).size]
    if not guided and not critics:
        return []
    iqms = iqm_intervals(guided, reps) if guided else {}
    lines = [
        "",
        "The guided policy and the critic check (each seed's mean over its last "
        f"{last} evaluations that logged them). Guided: the student with its advisors kept "
        "at test time, the method choosing among their actions and its own (JSRL: the guide "
        "for its current horizon, then the student), IQM over the seeds that logged it. "
        "Critic: its mean Q(s, mu(s)) over the states the student alone visited in "
        "evaluation, beside the discounted return collected from them, medians over seeds, "
        "and the ratio of those two medians; then each seed's own ratio, their median and "
        "[lowest, highest] over seeds. A ratio above 1 is overestimation.",
        "",
        CHECKS_START,
        "| method | library | guided: seeds | guided: final, mean ± std | guided: IQM [95% CI] "
        "| critic's value | discounted return | critic / actual "
        "| per seed: median [range] |",
        "|---|---|---|---|---|---|---|---|---|",
    ]
    for cond in conditions:
        key = cond.label + f" [{cond.library}]"
        shown = ["-", "-", "-"]
        if key in guided:
            finals, (estimate, low, high) = guided[key], iqms[key]
            few = "†" if len(finals) < min_seeds else ""
            shown = [
                f"{len(finals)}{few}",
                f"{finals.mean():.1f} ± {finals.std():.1f}",
                f"{estimate:.1f} [{low:.1f}, {high:.1f}]",
            ]
        critic, actual = (cond.check_finals(c, last) for c in (CRITIC, ACTUAL))
        values = ["-", "-", "-", "-"]
        if critic.size and actual.size:
            q, collected = float(np.median(critic)), float(np.median(actual))
            ratio = f"{q / collected:.2f}" if collected > 0 else "-"
            ratios = cond.critic_ratios(last)
            per_seed = (
                f"{np.median(ratios):.2f} [{ratios.min():.2f}, {ratios.max():.2f}]"
                if ratios.size
                else "-"
            )
            values = [f"{q:.1f}", f"{collected:.1f}", ratio, per_seed]
        lines.append(f"| {cond.label} | {cond.library} | " + " | ".join(shown + values) + " |")
    return [*lines, CHECKS_END]


GUIDED, CRITIC, ACTUAL = "eval_return_guided", "eval_value_critic", "eval_value_actual"
Q_MEAN = "q_mean"
CHECKS = (GUIDED, CRITIC, ACTUAL, Q_MEAN)
"""The metrics columns of the guided policy's evaluation, of the critic check, and of the
critic's mean value over the last update batch (``q_mean``)."""

CLAIMS_START = "<!-- --8<-- [start:claims] -->"
CLAIMS_END = "<!-- --8<-- [end:claims] -->"
"""Around a report's table of verdicts on its spec's claims."""

CHECKS_START = "<!-- --8<-- [start:checks] -->"
CHECKS_END = "<!-- --8<-- [end:checks] -->"
"""Around a report's table of the guided policy and the critic check."""

TABLE_START = "<!-- --8<-- [start:table] -->"
TABLE_END = "<!-- --8<-- [end:table] -->"
"""Around a report's table: the results pages include it from there (pymdownx.snippets)."""

RUN_LAST_EVALUATIONS = 3
"""A single run's final return in its report: the mean of this many last evaluations."""


def write_run_report(run: Path, out: Path | None = None) -> Path:
    """Write ``report.md``, ``curves.png`` and ``usage.png`` for one run's folder.

    The report gives the run's final return (the mean of its last 3 evaluations), its
    evaluations, who acted (the share of steps of each advisor and of the student), and the
    critic check: the critic's value at the evaluated states beside the discounted return
    collected from them.

    Returns:
        The report's path.
    """
    out = out or run
    out.mkdir(parents=True, exist_ok=True)
    with (run / "metrics.csv").open() as handle:
        rows = list(csv.DictReader(handle))
    if not rows:
        raise ValueError(f"{run}: metrics.csv holds no evaluation yet")

    def column(key: str) -> NDArray[np.float64]:
        return np.array([float(r.get(key) or "nan") for r in rows], dtype=np.float64)

    steps, returns = column("step"), column("eval_return")
    acted = [k for k in rows[0] if k.startswith("acted_")]
    gated = [k for k in rows[0] if k.startswith("gated_")]
    condition = Condition(
        "run",
        run.name,
        "default",
        steps,
        [returns],
        [{k[6:]: column(k) for k in acted}],
        [{k[6:]: column(k) for k in gated}],
    )
    final = float(returns[-RUN_LAST_EVALUATIONS:].mean())
    lines = [
        f"# {run}",
        "",
        f"Final return: {final:.1f}, the mean of the last {min(len(rows), RUN_LAST_EVALUATIONS)} "
        f"evaluations (the student alone), after {int(steps[-1])} steps; best evaluation "
        f"{float(np.nanmax(returns)):.1f}.",
        "",
        "| step | return | "
        + " | ".join([*(f"acted: {k[6:]}" for k in acted), *(f"gated: {k[6:]}" for k in gated)])
        + " | critic's value | discounted return | critic / actual |",
        "|---|---|" + "---|" * (len(acted) + len(gated)) + "---|---|---|",
    ]
    for row in rows:
        critic, actual = (
            float(row.get(k) or "nan") for k in ("eval_value_critic", "eval_value_actual")
        )
        ratio = f"{critic / actual:.2f}" if np.isfinite(critic) and actual > 0 else "-"
        shown = [f"{critic:.1f}", f"{actual:.1f}"] if np.isfinite(critic) else ["-", "-"]
        lines.append(
            f"| {row['step']} | {float(row['eval_return']):.1f} | "
            + " | ".join(f"{float(row[k] or 'nan'):.2f}" for k in [*acted, *gated])
            + f" | {shown[0]} | {shown[1]} | {ratio} |"
        )
    lines += [
        "",
        "Critic check: the critic's mean Q(s, mu(s)) over the evaluated states, beside the "
        "discounted return collected from them; a ratio above 1 is overestimation."
        + (
            " Gated: the share of the steps since the previous evaluation in which the gate "
            "had closed the advisor."
            if gated
            else ""
        ),
        "",
        "![learning curve](curves.png)",
        "",
        "![who acted](usage.png)",
        "",
    ]
    _plot_curves([condition], out / "curves.png", reps=200)
    _plot_usage([condition], out / "usage.png")
    report = out / "report.md"
    report.write_text("\n".join(lines))
    return report


def _plot_curves(conditions: list[Condition], path: Path, reps: int) -> None:
    plt = _pyplot()
    # in the spec's order, which is the order the conditions come in
    libraries = list(dict.fromkeys(c.library for c in conditions if c.library != NO_LIBRARY))
    libraries = libraries or [NO_LIBRARY]
    labels = list(dict.fromkeys(c.label for c in conditions))  # one colour each, every panel
    colours = {label: f"C{i % 10}" for i, label in enumerate(labels)}
    fig, axes = plt.subplots(1, len(libraries), figsize=(5 * len(libraries), 3.6), squeeze=False)
    for ax, library in zip(axes[0], libraries, strict=True):
        for cond in conditions:
            if cond.library not in (library, NO_LIBRARY):
                continue
            curves = ema(cond.aligned())
            steps = cond.steps[: curves.shape[1]]
            mean = curves.mean(axis=0)
            ax.plot(steps, mean, label=cond.label, color=colours[cond.label])
            if len(curves) > 1:
                _, ci = interval_estimates(
                    {"c": curves}, lambda x: x.mean(axis=0), max(200, reps // 10)
                )
                ax.fill_between(steps, ci["c"][0], ci["c"][1], alpha=0.2, color=colours[cond.label])
        ax.set_title(f"library: {library}")
        ax.set_xlabel("environment steps")
        ax.xaxis.set_major_formatter(_thousands())
        ax.set_ylabel(f"return (EMA over {EMA_SPAN} evaluations)")
        ax.legend(fontsize=8)
    fig.suptitle("mean over seeds, 95% bootstrap CI", fontsize=9)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


def _plot_usage(conditions: list[Condition], path: Path) -> None:
    plt = _pyplot()
    advised = [c for c in conditions if c.usage and any(len(u) > 1 for u in c.usage)]
    fig, axes = plt.subplots(
        1, max(1, len(advised)), figsize=(4.5 * max(1, len(advised)), 3.4), squeeze=False
    )
    for ax, cond in zip(axes[0], advised, strict=False):
        names = list(cond.usage[0])
        n = min(len(u[names[0]]) for u in cond.usage)
        shares = np.stack([np.mean([u[k][:n] for u in cond.usage], axis=0) for k in names])
        ax.stackplot(cond.steps[:n], shares, labels=names)
        gated = cond.gated[0] if cond.gated and len(cond.gated) == len(cond.usage) else {}
        for name, style in zip(gated, itertools.cycle(("--", ":", "-.")), strict=False):
            closed = np.mean([g[name][:n] for g in cond.gated], axis=0)
            ax.plot(cond.steps[:n], closed, "k" + style, linewidth=1, label=f"{name}: gated")
        ax.set_title(f"{cond.label} [{cond.library}]", fontsize=9)
        ax.set_xlabel("environment steps")
        ax.xaxis.set_major_formatter(_thousands())
        ax.set_ylabel("share of steps acted (dashed: gated)")
        ax.set_ylim(0, 1)
        ax.legend(fontsize=7, loc="lower left")
    if not advised:
        axes[0][0].text(0.5, 0.5, "no run used advice", ha="center")
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


def _thousands() -> Any:
    """Tick labels ``50k`` for 50,000 steps (full numbers run into each other)."""
    from matplotlib.ticker import FuncFormatter

    return FuncFormatter(lambda x, _: f"{x / 1000:g}k" if x else "0")


def _pyplot() -> Any:
    matplotlib = require("matplotlib", "experiments", "The sweep report's plots")
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    return plt
