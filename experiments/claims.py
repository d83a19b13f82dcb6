"""The claims of the sweeps under a folder, judged: the LEA paper's C1-C5, and every claim a
spec pre-registered.

    python experiments/claims.py docs/results > docs/results/claims.md

The paper's claims are written here, on the sweeps of Figs. 3-6 at the scale of 2 cores
(``fig3-beta``, ``fig4-random-advisors``, ``fig5-advisor-quality``, ``fig6-source-tasks``): those
sweeps ran before specs stated claims. Every other sweep is judged on the claims its recorded
spec states. Either way the verdicts come from `adapters.sweeps.verdicts`: a run's score
is the mean of its last ``last_evaluations`` evaluations; a comparison is an interquartile mean
over seeds (or a median time to the threshold) with a 95% stratified-bootstrap interval; a
verdict needs 5 seeds a side, a claim against a fixed level needs some run near that level, and
"sooner" needs the whole interval of the gap above 0.
"""

from __future__ import annotations

import argparse
from pathlib import Path

import numpy as np

from adapters.cli import one_line_errors
from adapters.sweeps.record import recorded_spec
from adapters.sweeps.report import ACTUAL, CRITIC, Q_MEAN, load_conditions
from adapters.sweeps.spec import Claim
from adapters.sweeps.verdicts import VERDICT_HEADER, Scores, Verdict, judge_claims
from advice_gym.zoo import read_manifest

REPS = 2000
NONE = "none/no-advice/default"
FIG6_LIBRARIES = {
    "one": ["td3-Walker2dSmallThigh"],
    "two": ["td3-Walker2dSmallThigh", "td3-Walker2dBigFoot"],
    "three": ["td3-Walker2dSmallThigh", "td3-Walker2dBigFoot", "td3-Walker2dGravityOneAndQuarter"],
}


def best_advisor_return(files: list[str]) -> float:
    """The best target return the zoo's manifest measured for these advisors."""
    measured = {e["file"]: e["measured"]["target"]["return"] for e in read_manifest()}
    return float(max(measured[f"{name}.safetensors"] for name in files))


def paper_claims() -> dict[str, list[Claim]]:
    """C1-C5 of the LEA paper, by sweep folder."""
    fig4 = [
        Claim(id="C1", kind="ratio", a=f"lea-v/random-{k}/default", b=NONE, bound=0.9)
        for k in (1, 2, 3)
    ]
    for k in (1, 2, 3):  # C2 as the paper states it: LEA-V above LEA-P, LEA-P below DDPG
        fig4.append(
            Claim(
                id="C2",
                kind="difference",
                a=f"lea-v/random-{k}/default",
                b=f"lea-p/random-{k}/default",
            )
        )
        fig4.append(Claim(id="C2", kind="difference", a=NONE, b=f"lea-p/random-{k}/default"))
    fig5 = [
        Claim(id="C3", kind="ratio", a="lea-v/weak/default", b=NONE, bound=0.9),
        Claim(id="C3", kind="difference", a=NONE, b="rpl/weak/default"),
    ]
    fig5 += [
        Claim(id="C3", kind="sooner", a=f"{m}/strong/default", b=NONE)
        for m in ("lea-v", "lea-p", "rpl")
    ]
    fig6 = []
    for library, files in FIG6_LIBRARIES.items():
        best = best_advisor_return(files)
        fig6 += [
            Claim(id="C4", kind="sooner", a=f"lea-v/{library}/default", b=NONE),
            Claim(
                id="C4",
                kind="above",
                a=f"lea-v/{library}/default",
                bound=best,
                text="LEA-V ends above its best advisor",
            ),
            Claim(
                id="C4",
                kind="below",
                a=f"lea-p/{library}/default",
                bound=best,
                text="LEA-P is capped by its advisors",
            ),
        ]
    fig6 += [
        Claim(id="C4", kind="sooner", a="lea-v/two/default", b="lea-v/one/default"),
        Claim(id="C4", kind="sooner", a="lea-v/three/default", b="lea-v/two/default"),
    ]
    fig6 += [
        Claim(id="C4 (A2T, for comparison)", kind="difference", a=f"a2t/{library}/default", b=NONE)
        for library in FIG6_LIBRARIES
    ]
    base = "none/no-advice/beta=0"
    expert = best_advisor_return(["ddpg-finger-turn_hard-expert"])
    fig3 = []
    for beta in (100, 1000):
        label = f"lea-p/expert/beta={beta}"
        fig3 += [
            Claim(
                id="C5",
                kind="difference",
                a=label,
                b=base,
                at_step=30000,
                text="a large beta learns faster at first",
            ),
            Claim(
                id="C5",
                kind="near",
                a=label,
                bound=expert,
                tolerance=0.25,
                text="a large beta ends near the expert",
            ),
        ]
    fig3 += [
        Claim(
            id="C5",
            kind="near",
            a=f"lea-p/expert/beta={beta}",
            b=base,
            tolerance=0.2,
            text="a small beta ends like DDPG",
        )
        for beta in (0, 1, 10)
    ]
    return {
        "fig4-random-advisors": fig4,
        "fig5-advisor-quality": fig5,
        "fig6-source-tasks": fig6,
        "fig3-beta": fig3,
    }


def claims(root: Path) -> list[tuple[str, Verdict]]:
    """``(sweep, verdict)`` rows: the paper's claims, then each sweep's pre-registered ones."""
    rows: list[tuple[str, Verdict]] = []
    written = paper_claims()
    folders = sorted(p for p in root.iterdir() if (p / "spec.json").exists())
    for name, stated in written.items():
        spec = recorded_spec(root / name)
        if spec is None:
            rows += [(name, Verdict(c, f"{c.kind}: {c.a}", "-", "not run", "0")) for c in stated]
            continue
        rows += [(name, v) for v in judge_claims(stated, Scores.load(spec, root / name), REPS)]
    for folder in folders:
        spec = recorded_spec(folder)
        if folder.name in written or spec is None or not spec.claims:
            continue
        rows += [
            (folder.name, v) for v in judge_claims(spec.claims, Scores.load(spec, folder), REPS)
        ]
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
    rows = []
    for folder in sorted(p for p in root.iterdir() if (p / "spec.json").exists()):
        spec, conditions, _ = load_conditions(folder)
        for cond in conditions:
            q_values = cond.check_finals(Q_MEAN, 1)  # each seed's last logged value
            if not q_values.size:
                continue
            final = float(np.median(cond.finals(spec.last_evaluations)))
            critic, actual = (
                cond.check_finals(column, spec.last_evaluations) for column in (CRITIC, ACTUAL)
            )
            q_at, collected = (
                float(np.median(v)) if v.size else float("nan") for v in (critic, actual)
            )
            label = "/".join((cond.method, cond.library, cond.variant))
            rows.append((folder.name, label, float(np.median(q_values)), final, q_at, collected))
    return rows


def main(argv: list[str] | None = None) -> None:
    parser = argparse.ArgumentParser(prog=Path(__file__).name, description=__doc__.split("\n")[0])
    parser.add_argument(
        "root", type=Path, nargs="?", default=Path("docs/results"), help="a folder of sweeps"
    )
    root = parser.parse_args(argv).root
    with one_line_errors(parser.prog):
        if not root.is_dir():
            raise ValueError(f"{root}: no such folder")
        verdicts = claims(root)
    print("| sweep | " + " | ".join(VERDICT_HEADER) + " |")
    print("|---" * (len(VERDICT_HEADER) + 1) + "|")
    for sweep, v in verdicts:
        print("| " + " | ".join([sweep, *v.cells()]) + " |")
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
