"""The paper's experiments as sweep specs: each ``cpu`` spec is its ``paper`` spec scaled down,
and every paper spec expands and starts."""

from __future__ import annotations

import fnmatch
import json
from pathlib import Path

import numpy as np
import pytest

pytest.importorskip("torch")

from adapters.sweeps.runner import run_one
from adapters.sweeps.spec import load_spec

EXPERIMENTS = Path(__file__).resolve().parent.parent / "experiments"
PAPER = sorted((EXPERIMENTS / "paper").glob("*.yaml"))
CPU = sorted((EXPERIMENTS / "cpu").glob("*.yaml"))
FIGURES = ("fig3", "fig4", "fig5", "fig6")


def test_every_figure_has_a_paper_and_a_cpu_spec():
    for figure in FIGURES:
        assert any(p.name.startswith(figure) for p in PAPER), figure
        assert any(p.name.startswith(figure) for p in CPU), figure


@pytest.mark.parametrize("path", PAPER, ids=lambda p: p.stem)
def test_paper_specs_run_the_papers_protocol(path, tmp_path):
    spec = load_spec(path)
    assert spec.base["preset"] == "authors"
    assert spec.base["total_steps"] == 2_000_000
    assert spec.base["eval_episodes"] == 10
    assert len(spec.seeds) == 5
    assert len({r.folder for r in spec.runs(tmp_path)}) == len(spec.runs(tmp_path))


@pytest.mark.parametrize("path", CPU, ids=lambda p: p.stem)
def test_cpu_specs_are_their_paper_spec_scaled_down(path):
    spec = load_spec(path)
    stem = path.stem.split("-")[0]
    papers = [load_spec(p) for p in PAPER if p.name.startswith(stem)]
    paper = next(p for p in papers if p.base["env_id"] == spec.base["env_id"])
    assert (spec.methods, spec.libraries, spec.variants, spec.exclude) == (
        paper.methods,
        paper.libraries,
        paper.variants,
        paper.exclude,
    )
    assert spec.base["preset"] == paper.base["preset"] == "authors"
    assert len(spec.seeds) >= 3
    assert spec.base["total_steps"] < paper.base["total_steps"]


TINY = {
    "total_steps": 300,
    "eval_every": 300,
    "eval_episodes": 1,
    "checkpoint_every": 300,
    "tensorboard": False,
    "agent": {"warmup_steps": 100, "train_freq": 100, "gradient_steps": 2, "batch_size": 32},
}


@pytest.mark.parametrize("path", PAPER, ids=lambda p: p.stem)
def test_paper_specs_start(path, tmp_path):
    """One run of each method of the spec, for a few steps with the spec's advisors."""
    spec = load_spec(path)
    firsts = {}
    for run in spec.runs(tmp_path):
        firsts.setdefault(run.method, run)
    assert set(firsts) == set(spec.methods)
    for run in firsts.values():
        outcome = run_one(run, {**spec.base, **TINY})
        assert outcome.status == "done", (run.id, outcome.error)
        config = json.loads((run.folder / "config.json").read_text())
        assert config["env_id"] == spec.base["env_id"]
        assert config["agent"]["optimizer"] == "rmsprop"  # the authors' regime
        assert config["advice"]["method"] == run.method
        assert len(config["advice"]["advisors"]) == len(run.advisors)
        assert (run.folder / "metrics.csv").read_text().count("\n") >= 2


def _fake_sweep(root: Path, spec_path: Path, final_return, seeds=None) -> None:
    """Metrics for every run of a cpu spec: 15 evaluations rising to ``final_return(run)``."""
    spec = load_spec(spec_path)
    if seeds is not None:
        spec = spec.model_copy(update={"seeds": tuple(seeds)})
    folder = root / spec_path.stem
    folder.mkdir(parents=True)
    (folder / "spec.json").write_text(spec.model_dump_json())
    for run in spec.runs(folder):
        run.folder.mkdir(parents=True)
        top = final_return(run)
        rows = ["step,eval_return"]
        rows += [f"{(i + 1) * 10000},{top * min(1.0, (i + 1) / 5):.3f}" for i in range(15)]
        (run.folder / "metrics.csv").write_text("\n".join(rows) + "\n")
        (run.folder / "done.json").write_text("{}")


def _claims_module():
    from conftest import experiment_script

    claims = experiment_script("claims")
    claims.REPS = 200
    return claims


def fig4(run):  # LEA-V as DDPG whatever the library; LEA-P loses 20 per random advisor
    k = int(run.library[-1]) if run.library.startswith("random") else 0
    return 300 + run.seed - (20 * k if run.method == "lea-p" else 0)


def fig5(run):  # with the weak advisor LEA-V gains, RPL loses
    gains = {"lea-v": 50, "rpl": -100}
    return 600 + run.seed + (gains.get(run.method, 0) if run.library == "weak" else 0)


@pytest.mark.parametrize("seeds", [None, range(5)], ids=["3 seeds", "5 seeds"])
def test_the_claims_are_judged_from_the_sweeps(tmp_path, seeds):
    claims = _claims_module()
    _fake_sweep(tmp_path, EXPERIMENTS / "cpu" / "fig4-random-advisors.yaml", fig4, seeds)
    _fake_sweep(tmp_path, EXPERIMENTS / "cpu" / "fig5-advisor-quality.yaml", fig5, seeds)
    rows = claims.claims(tmp_path)
    by_claim: dict[str, list[str]] = {}
    for _, verdict in rows:
        by_claim.setdefault(verdict.claim.id, []).append(verdict.verdict)
    if seeds is None:  # the spec's 3 seeds: no verdict
        assert set(by_claim["C1"] + by_claim["C2"] + by_claim["C3"]) <= {"too few seeds"}
    else:
        assert by_claim["C1"] == ["held"] * 3
        assert by_claim["C2"] == ["held"] * 6  # LEA-V above LEA-P, LEA-P below DDPG, k = 1-3
        assert by_claim["C3"][:2] == ["held", "held"]
        assert by_claim["C3"][2:] == ["did not hold"] * 3  # a tie is not "sooner"
    assert set(by_claim["C4"] + by_claim["C5"]) == {"not run"}


def test_publishing_copies_the_finished_runs_and_their_spec_but_no_checkpoint(tmp_path, capsys):
    from conftest import experiment_script

    _fake_sweep(tmp_path, EXPERIMENTS / "cpu" / "fig4-random-advisors.yaml", fig4)
    sweep, into = tmp_path / "fig4-random-advisors", tmp_path / "published"
    spec = load_spec(EXPERIMENTS / "cpu" / "fig4-random-advisors.yaml")
    runs = list(spec.runs(sweep))
    (runs[0].folder / "done.json").unlink()  # one run in flight, with a checkpoint
    (runs[0].folder / "checkpoint.pt").write_bytes(b"")
    (runs[1].folder / "checkpoint.pt").write_bytes(b"")
    experiment_script("publish").main([str(sweep), str(into)])
    assert capsys.readouterr().out.startswith(f"{len(runs) - 1} finished runs of {sweep}")
    assert (into / "spec.json").read_text() == (sweep / "spec.json").read_text()
    copied = {p.parent for p in into.glob("*/*/*/seed*/metrics.csv")}
    assert copied == {into / r.folder.relative_to(sweep) for r in runs[1:]}
    assert not list(into.rglob("checkpoint.pt")) and (into / "report.md").is_file()


@pytest.mark.parametrize("script", ["publish", "claims"])
def test_the_results_scripts_end_on_a_folder_that_is_no_sweep_with_one_line(
    tmp_path, capsys, script
):
    from conftest import experiment_script

    missing, into = tmp_path / "missing", tmp_path / "published"
    argv = [str(missing), str(into)] if script == "publish" else [str(missing)]
    with pytest.raises(SystemExit) as exit:
        experiment_script(script).main(argv)
    assert exit.value.code == 2
    (line,) = capsys.readouterr().err.strip().splitlines()
    problem = {"publish": "not a sweep's folder (it has no spec.json)", "claims": "no such folder"}
    assert line == f"{script}.py: error: {missing}: {problem[script]}"
    assert not into.exists()  # nothing written


def test_the_critic_table_sets_each_critic_beside_what_it_estimates(tmp_path):
    claims = _claims_module()
    _fake_sweep(tmp_path, EXPERIMENTS / "cpu" / "fig4-random-advisors.yaml", lambda run: 100.0)
    spec = load_spec(EXPERIMENTS / "cpu" / "fig4-random-advisors.yaml")
    for run in spec.runs(tmp_path / "fig4-random-advisors"):
        if run.method != "lea-v" or run.library != "random-1":
            continue
        # the critic rises 10 an evaluation, the actual values stay at 5 + seed
        rows = ["step,eval_return,q_mean,eval_value_critic,eval_value_actual"]
        rows += [f"{(i + 1) * 10000},100,{i},{10 * i},{5 + run.seed}" for i in range(15)]
        (run.folder / "metrics.csv").write_text("\n".join(rows) + "\n")
    table = {row[1]: row[2:] for row in claims.critic_values(tmp_path)}
    q, final, critic, actual = table["lea-v/random-1/default"]
    last = spec.last_evaluations  # the mean of the last evaluations of each seed
    assert (q, final) == (14.0, 100.0)
    assert critic == np.mean([10 * i for i in range(15 - last, 15)])
    assert actual == 6.0  # the median over seeds 0, 1, 2 of 5 + seed
    assert "none/no-advice/default" not in table  # no q_mean: the fake DDPG runs logged none


def test_the_authors_regime_main_job_is_a_part_of_fig5_at_cpu_scale(tmp_path):
    main_job = load_spec(EXPERIMENTS / "main-authors-regime.yaml")
    fig5 = load_spec(EXPERIMENTS / "cpu" / "fig5-advisor-quality.yaml")
    assert main_job.base == fig5.base and main_job.seeds == fig5.seeds
    assert set(main_job.methods) <= set(fig5.methods)
    assert all(fig5.libraries[name] == lib for name, lib in main_job.libraries.items())
    runs = {r.id for r in main_job.runs(tmp_path)}
    assert runs <= {r.id for r in fig5.runs(tmp_path)} and len(runs) == 9


MAIN_JOBS = [  # (a main job's spec, the spec whose runs it repeats on new seeds)
    ("main-lea-p", "advisor-quality-hopper"),  # the README's (the Makefile's MAIN_SPEC)
    ("main", "reuse-hopper"),  # the one before it
]

RUN_AFTER_ITS_VERDICT = {  # a main job: the sweeps on its seeds, written after its runs had
    # been published, which therefore could not have informed its choice of configuration
    "main": {"modern-goal-hopper-10-seeds"},
}


@pytest.mark.parametrize("name, source", MAIN_JOBS)
def test_a_main_job_trains_as_its_source_specs_runs_on_seeds_no_other_sweep_ran(
    tmp_path, name, source
):
    """A main job: every configuration is its source spec's but for its length and seed, its
    5 seeds are ones no other committed sweep on Hopper-v5 ran, and each claim compares two of
    its conditions."""
    from adapters.sweeps.checks import check_runs
    from adapters.sweeps.record import recorded_spec

    main_job = load_spec(EXPERIMENTS / f"{name}.yaml")
    source_spec = load_spec(EXPERIMENTS / "modern" / f"{source}.yaml")
    runs = main_job.runs(tmp_path / "main")
    check_runs(main_job, runs)
    assert len(main_job.seeds) == main_job.min_seeds == 5 and len(runs) == 15
    reference = {(r.condition, r.seed): r for r in source_spec.runs(tmp_path / "source")}
    for run in runs:
        mine = run.config_overrides(main_job.base)
        theirs = reference[(run.condition, 0)].config_overrides(source_spec.base)
        for key in ("seed", "total_steps", "out_dir"):
            mine.pop(key, None), theirs.pop(key, None)
        assert mine == theirs, run.id
    assert main_job.base["total_steps"] == 25000 < source_spec.base["total_steps"]
    results = EXPERIMENTS.parent / "docs" / "results"
    hopper_seeds = (
        {  # every other committed sweep on Hopper-v5, and TD3's parity runs there
            seed
            for folder in results.iterdir()
            if (spec := recorded_spec(folder)) is not None
            and spec.name != main_job.name
            and spec.name not in RUN_AFTER_ITS_VERDICT.get(name, set())
            and spec.base.get("env_id") == "Hopper-v5"
            for seed in spec.seeds
        }
        | {int(p.name[4:]) for p in results.glob("learning-parity*/Hopper-v5/td3/*/seed*")}
    )
    assert {0, 1, 2, 3, 4} <= hopper_seeds and hopper_seeds.isdisjoint(main_job.seeds)
    conditions = {"/".join(r.condition) for r in runs}
    assert {c.id for c in main_job.claims} == {"M1", "M2", "M3"}
    assert all({c.a, c.b} <= conditions for c in main_job.claims)


def test_the_makefiles_main_job_is_the_first_main_job():
    makefile = (EXPERIMENTS.parent / "Makefile").read_text()
    assert f"MAIN_SPEC ?= experiments/{MAIN_JOBS[0][0]}.yaml" in makefile


MODERN = sorted((EXPERIMENTS / "modern").glob("*.yaml"))


@pytest.mark.parametrize("path", MODERN, ids=lambda p: p.stem)
def test_modern_specs_are_todays_regime_and_their_claims_name_real_methods(path, tmp_path):
    from adapters.sweeps.checks import check_runs
    from advice_gym.algorithms import METHODS

    spec = load_spec(path)
    assert spec.base["preset"] == "modern" and spec.base["agent.algorithm"] == "td3"
    assert "CPU-hours" in path.read_text().split("\nname:")[0]  # the header states its budget
    runs = spec.runs(tmp_path)
    check_runs(spec, runs)  # every configuration, task and advisor file resolves
    conditions = {"/".join(r.condition) for r in runs}
    for claim in spec.claims:
        for side in filter(None, (claim.a, claim.b)):
            assert side.split("/")[0] in METHODS, side
            assert side in conditions, side  # a claim names a condition its spec runs


SHARED_RUNS = [  # (spec, the spec whose runs it copies, the runs copied, how many)
    ("exploration-hopper", "advisor-quality-hopper", {"*/*/default/*"}, 15),
    ("critic-choice-hopper", "ablation-hopper", {"*/*/paper/*", "*/*/reuse-1/*"}, 6),
    ("reuse-hopper", "advisor-quality-hopper", {"*/*/default/*"}, 15),
    ("walker2d-ibrl-critic", "walker2d-advice", {"*/*/default/*"}, 10),
    ("walker2d-adversary-lea-p", "walker2d-advice", {"none/*/default/*"}, 5),
    ("lea-p-terms-hopper", "advisor-quality-hopper", {"*/*/default/*"}, 15),
    ("goal-hopper-10-seeds", "advisor-quality-hopper", {"*/*/default/seed[0-4]"}, 10),
    ("jsrl-horizon-mean-weak-hopper", "advisor-quality-hopper", {"*/*/default/*"}, 10),
    ("jsrl-horizon-mean-weak-hopper", "jsrl-horizon-hopper", {"jsrl/weak/guide/*"}, 5),
]


@pytest.mark.parametrize("name, source, patterns, count", SHARED_RUNS, ids=lambda v: str(v))
def test_a_spec_that_copies_another_specs_runs_has_their_configuration(
    tmp_path, name, source, patterns, count
):
    """Copied runs are valid only while each has the configuration this spec would train."""
    from advice_gym.algorithms import load_config
    from advice_gym.algorithms.methods import canonical_dump

    spec = load_spec(EXPERIMENTS / "modern" / f"{name}.yaml")
    other = load_spec(EXPERIMENTS / "modern" / f"{source}.yaml")
    theirs = {r.id: r for r in other.runs(tmp_path)}
    shared = [
        r
        for r in spec.runs(tmp_path)
        if any(fnmatch.fnmatchcase(f"{'/'.join(r.condition)}/seed{r.seed}", p) for p in patterns)
    ]
    assert len(shared) == count and all(r.id in theirs for r in shared)
    for run in shared:
        ours = load_config(overrides=run.config_overrides(spec.base))
        made = load_config(overrides=theirs[run.id].config_overrides(other.base))
        assert canonical_dump(ours) == canonical_dump(made), run.id
