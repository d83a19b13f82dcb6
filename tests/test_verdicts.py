"""Verdicts on pre-registered claims, on synthetic sweeps whose answer is known."""

from __future__ import annotations

import numpy as np
import pytest

pytest.importorskip("rliable")

from adapters.sweeps.record import SweepFolderError, check_folder, record_spec
from adapters.sweeps.spec import Claim, SweepSpec
from adapters.sweeps.statistics import BOOTSTRAP_SEED, bootstrap, iqm
from adapters.sweeps.verdicts import STREAMS, Scores, judge, judge_claims

NONE = "none/no-advice/default"
ADVISED = "lea-v/strong/default"


def _spec(seeds: int, claims: tuple[Claim, ...] = (), threshold: float | None = 100.0) -> SweepSpec:
    return SweepSpec(
        name="synthetic",
        methods=("none", "lea-v"),
        libraries={"strong": ({"format": "random"},)},
        seeds=tuple(range(seeds)),
        last_evaluations=3,
        threshold=threshold,
        claims=claims,
    )


def _scores(spec: SweepSpec, curves: dict[str, list[list[float]]]) -> Scores:
    steps = np.arange(1, 11, dtype=np.float64) * 1000
    return Scores(
        spec,
        {
            label: [(steps, np.array(c, dtype=np.float64)) for c in runs]
            for label, runs in curves.items()
        },
    )


def _flat(level: float, seeds: int, spread: float = 1.0) -> list[list[float]]:
    return [[level + spread * s] * 10 for s in range(seeds)]


def _verdict(claim: Claim, seeds: int, curves: dict[str, list[list[float]]], **spec) -> str:
    spec_ = _spec(seeds, (claim,), **spec)
    (verdict,) = judge_claims(spec_.claims, _scores(spec_, curves), reps=300)
    return verdict.verdict


def test_a_clear_ratio_holds_with_five_seeds_and_is_too_few_with_three():
    claim = Claim(id="G1", kind="ratio", a=ADVISED, b=NONE, bound=2.0)
    for seeds, expected in ((5, "held"), (3, "too few seeds"), (4, "too few seeds")):
        curves = {ADVISED: _flat(300, seeds), NONE: _flat(100, seeds)}
        assert _verdict(claim, seeds, curves) == expected
    curves = {ADVISED: _flat(150, 5), NONE: _flat(100, 5)}
    assert _verdict(claim, 5, curves) == "did not hold"
    wide = {ADVISED: [[50.0] * 10, [400.0] * 10] * 2 + [[200.0] * 10], NONE: _flat(100, 5)}
    assert _verdict(claim, 5, wide) == "inconclusive"


def test_a_bound_inside_the_resampling_error_is_inconclusive():
    a, b = np.array([150.0, 230.0, 260.0, 300.0, 420.0]), 100.0 + np.arange(5.0)
    spread = {ADVISED: [[v] * 10 for v in a], NONE: _flat(100, 5)}
    lows = [
        bootstrap(lambda x, y: iqm(x) / iqm(y), [a, b], 300, BOOTSTRAP_SEED + k)[1]
        for k in range(STREAMS)
    ]
    assert len(set(lows)) > 1  # the streams' lower ends differ: the bound can sit between them
    bound = lows[0] - 1e-9  # the report's stream alone says "held"
    (verdict,) = judge_claims(
        (Claim(id="G1", kind="ratio", a=ADVISED, b=NONE, bound=bound),),
        _scores(_spec(5), spread),
        reps=300,
    )
    agree = sum(low > bound for low in lows)
    assert 1 <= agree < STREAMS
    assert verdict.verdict == "inconclusive"
    assert verdict.estimate.endswith(f"({agree} of {STREAMS} bootstrap streams say held)")
    clear = Claim(id="G1", kind="ratio", a=ADVISED, b=NONE, bound=min(lows) - 0.01)
    (held,) = judge_claims((clear,), _scores(_spec(5), spread), reps=300)
    assert held.verdict == "held" and "streams" not in held.estimate


def test_a_score_at_a_step_reads_the_evaluations_up_to_it():
    spec = _spec(5)
    rising = [[float(10 * i) for i in range(1, 11)] for _ in range(5)]  # 10, 20, ..., 100
    scores = _scores(spec, {ADVISED: rising})
    assert scores.score(ADVISED, at_step=5000).tolist() == [40.0] * 5  # mean of 30, 40, 50
    assert scores.score(ADVISED).tolist() == [90.0] * 5  # mean of 80, 90, 100


def test_a_level_no_run_approaches_is_not_testable():
    above = Claim(id="C4", kind="above", a=ADVISED, bound=1000.0)
    below = Claim(id="C4", kind="below", a=ADVISED, bound=1000.0)
    low = {ADVISED: _flat(200, 5), NONE: _flat(300, 5)}
    assert _verdict(above, 5, low) == "not testable at this scale"
    assert _verdict(below, 5, low) == "not testable at this scale"  # it could not fail
    near = {ADVISED: _flat(700, 5), NONE: _flat(850, 5)}  # a run at 85% of the level
    assert _verdict(above, 5, near) == "did not hold"
    assert _verdict(below, 5, near) == "held"
    # 3 seeds of a 3-seed spec: a fact; 2 of a 5-seed spec's: the seeds to come may get near
    assert _verdict(above, 3, {k: v[:3] for k, v in low.items()}) == "not testable at this scale"
    (partial,) = judge_claims((above,), _scores(_spec(5), {k: v[:2] for k, v in low.items()}))
    assert partial.verdict == "too few seeds"


def test_sooner_is_strict_and_a_threshold_neither_reaches_is_not_reached():
    claim = Claim(id="G3", kind="sooner", a=ADVISED, b=NONE)
    same = {ADVISED: _flat(200, 5), NONE: _flat(200, 5)}
    assert _verdict(claim, 5, same) == "did not hold"  # a tie is not "sooner"
    never = {ADVISED: _flat(10, 5), NONE: _flat(20, 5)}
    assert _verdict(claim, 5, never) == "not reached"
    assert _verdict(claim, 3, {k: v[:3] for k, v in never.items()}) == "not reached"
    # 2 of a 5-seed spec's seeds: the 3 to come may reach it, so no verdict yet
    (partial,) = judge_claims((claim,), _scores(_spec(5), {k: v[:2] for k, v in never.items()}))
    assert partial.verdict == "too few seeds" and partial.seeds == "2 and 2"
    early = [[0.0] + [1000.0] * 9 for _ in range(5)]  # crosses 100 at the second evaluation
    late = [[0.0] * 7 + [1000.0] * 3 for _ in range(5)]  # at the eighth
    assert _verdict(claim, 5, {ADVISED: early, NONE: late}) == "held"
    assert _verdict(claim, 5, {ADVISED: late, NONE: early}) == "did not hold"


def test_near_and_difference_and_missing_sides():
    near = Claim(id="C5", kind="near", a=ADVISED, b=NONE, tolerance=0.2)
    assert _verdict(near, 5, {ADVISED: _flat(105, 5), NONE: _flat(100, 5)}) == "held"
    assert _verdict(near, 5, {ADVISED: _flat(200, 5), NONE: _flat(100, 5)}) == "did not hold"
    difference = Claim(id="C3", kind="difference", a=NONE, b=ADVISED, bound=0.0)
    assert _verdict(difference, 5, {ADVISED: _flat(50, 5), NONE: _flat(100, 5)}) == "held"
    assert _verdict(difference, 5, {NONE: _flat(100, 5)}) == "not run yet"


def test_judge_reads_only_finished_runs(tmp_path):
    claim = Claim(id="G1", kind="ratio", a=ADVISED, b=NONE, bound=2.0)
    spec = _spec(5, (claim,))
    for run in spec.runs(tmp_path):
        run.folder.mkdir(parents=True)
        level = 300 if run.method == "lea-v" else 100
        rows = ["step,eval_return"] + [f"{i * 1000},{level + run.seed}" for i in range(1, 11)]
        (run.folder / "metrics.csv").write_text("\n".join(rows) + "\n")
        if run.seed < 4:  # the fifth seed of each condition is still training
            (run.folder / "done.json").write_text("{}")
    (verdict,) = judge(spec, tmp_path, reps=300)
    assert verdict.verdict == "too few seeds" and verdict.seeds == "4 and 4"
    for run in spec.runs(tmp_path):
        (run.folder / "done.json").write_text("{}")
    (verdict,) = judge(spec, tmp_path, reps=300)
    assert verdict.verdict == "held" and verdict.seeds == "5 and 5"


def test_the_report_prints_the_specs_verdicts_and_says_when_runs_are_missing(tmp_path):
    """``advice-gym report`` judges the claims the folder's spec states, as `judge` does."""
    from adapters.sweeps.report import CLAIMS_END, CLAIMS_START, write_report

    claims = (
        Claim(id="G1", kind="ratio", a=ADVISED, b=NONE, bound=2.0, text="twice TD3"),
        Claim(id="G2", kind="ratio", a=ADVISED, b=NONE, bound=4.0),
    )
    spec = _spec(5, claims, threshold=None)
    record_spec(spec, tmp_path, added=10)
    for run in spec.runs(tmp_path):
        run.folder.mkdir(parents=True)
        level = 300 if run.method == "lea-v" else 100
        rows = ["step,eval_return"] + [f"{i * 1000},{level + run.seed}" for i in range(1, 11)]
        (run.folder / "metrics.csv").write_text("\n".join(rows) + "\n")
        if run.method == "none":  # the advised runs are still training
            (run.folder / "done.json").write_text("{}")

    def verdicts() -> dict[str, list[str]]:
        text = write_report(tmp_path, reps=300).read_text()
        rule = "needs 5 seeds a side and the whole 95% interval beyond the bound, on each of"
        assert f"{rule} {STREAMS} bootstrap streams" in text
        rows = text[text.index(CLAIMS_START) : text.index(CLAIMS_END)].splitlines()[3:]
        cells = [[c.strip() for c in row.split("|")[1:-1]] for row in rows]
        return {claim: rest for claim, *rest in cells}

    assert {k: v[-1] for k, v in verdicts().items()} == {"G1": "not run yet", "G2": "not run yet"}
    for run in spec.runs(tmp_path):
        (run.folder / "done.json").write_text("{}")
    table = verdicts()
    assert table["G1"][0].endswith("> 2 (twice TD3)") and table["G1"][2:] == ["5 and 5", "held"]
    # the IQM of seeds 0-4 is that of seeds 1-3: 302 over 102
    assert table["G1"][1].startswith("2.96 [") and table["G2"][-1] == "did not hold"


def test_the_pre_registration_is_fixed_once_a_folder_has_its_spec(tmp_path):
    claim = Claim(id="G1", kind="ratio", a=ADVISED, b=NONE, bound=2.0)
    spec = _spec(5, (claim,))
    record_spec(spec, tmp_path, added=10)
    check_folder(spec, tmp_path, spec.runs(tmp_path))  # the same spec: fine
    for changed, said in (
        (_spec(5, (claim.model_copy(update={"bound": 1.5}),)), "claims: G1 changed"),
        (_spec(5, (claim,), threshold=50.0), "threshold: 100.0 there, 50.0 now"),
        (_spec(5, ()), "claims: G1 there, none now"),
    ):
        with pytest.raises(SweepFolderError, match="another spec") as error:
            check_folder(changed, tmp_path, changed.runs(tmp_path))
        assert said in str(error.value)
    renamed = spec.model_copy(update={"name": "synthetic-2"})
    with pytest.raises(SweepFolderError, match="name"):
        check_folder(renamed, tmp_path, renamed.runs(tmp_path))
    check_folder(renamed, tmp_path / "new", renamed.runs(tmp_path / "new"))  # its own folder


def test_a_claim_states_its_sides():
    with pytest.raises(ValueError, match="takes a and b"):
        Claim(id="x", kind="ratio", a=ADVISED)
    with pytest.raises(ValueError, match="takes no b"):
        Claim(id="x", kind="above", a=ADVISED, b=NONE, bound=1.0)
    with pytest.raises(ValueError, match="method/library/variant"):
        Claim(id="x", kind="above", a="lea-v", bound=1.0)
