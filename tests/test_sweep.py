"""Sweeps: expansion, resuming after a kill, failing runs, and the report."""

from __future__ import annotations

import csv
import json
import os
import re
import socket
import subprocess
import sys
from pathlib import Path

import pytest

pytest.importorskip("torch")

from adapters.cli import main
from adapters.sweeps.runner import run_one
from adapters.sweeps.spec import load_spec

SPEC = """
name: tiny
base:
  env_id: Pendulum-v1
  total_steps: 600
  eval_every: 100
  eval_episodes: 1
  checkpoint_every: 200
  tensorboard: false
  agent: {{hidden_sizes: [16], batch_size: 32, warmup_steps: 100}}
methods: [none, lea-v]
libraries:
  random-2: [{{format: random}}, {{format: random}}]
{extra}
seeds: [0, 1]
last_evaluations: 2
threshold: -1500
"""


def _spec(tmp_path: Path, extra: str = "") -> Path:
    path = tmp_path / "tiny.yaml"
    path.write_text(SPEC.format(extra=extra))
    return path


def test_the_grid_expands_to_stable_folders(tmp_path):
    spec = load_spec(_spec(tmp_path, "  missing: [{path: /missing.safetensors}]"))
    ids = [r.id for r in spec.runs(tmp_path)]
    assert ids == [
        "none/no-advice/default/seed0",
        "lea-v/random-2/default/seed0",
        "lea-v/missing/default/seed0",
        "none/no-advice/default/seed1",
        "lea-v/random-2/default/seed1",
        "lea-v/missing/default/seed1",
    ]


def test_excluded_conditions_are_left_out_and_library_sizes_are_checked(tmp_path):
    spec = load_spec(_spec(tmp_path, "  random-1: [{format: random}]"))
    pruned = spec.model_copy(update={"methods": ("lea-v", "rpl"), "exclude": ("rpl/random-2/*",)})
    conditions = {"/".join(r.condition) for r in pruned.runs(tmp_path)}
    assert conditions == {
        "lea-v/random-2/default",
        "lea-v/random-1/default",
        "rpl/random-1/default",
    }
    too_many = pruned.model_copy(update={"exclude": ()})
    with pytest.raises(ValueError, match=r"rpl/random-2/default: .*at most 1 .* with exclude"):
        too_many.runs(tmp_path)
    unused = pruned.model_copy(update={"exclude": ("rpl/random-2/*", "a2t/*")})
    with pytest.raises(ValueError, match=r"\['a2t/\*'\] match no condition"):
        unused.runs(tmp_path)


def test_bad_specs_are_one_line_user_errors(tmp_path, capsys):
    bad = tmp_path / "bad.yaml"
    bad.write_text("name: x\nmethods: [lea-q]\nseeds: [0]\n")
    assert main(["sweep", str(bad)]) == 2
    assert "bad.yaml: methods: unknown method 'lea-q'; choose from none," in capsys.readouterr().err


def _metrics(folder: Path) -> list[dict[str, str]]:
    rows = list(csv.DictReader((folder / "metrics.csv").open()))
    return [{k: v for k, v in r.items() if k != "steps_per_s"} for r in rows]


def test_a_sweep_stopped_mid_run_resumes(tmp_path):
    """One run left as a crash leaves it (stopped at step 300 of 600: the checkpoint of step
    200, and the lock of a process that is gone) is taken over and resumed by the next sweep,
    and ends exactly as the same run made in one go."""
    from adapters.runs import library_for_config
    from advice_gym.algorithms import Trainer, load_config

    spec = _spec(tmp_path)
    root = tmp_path / "sweep"
    loaded = load_spec(spec)
    (run,) = [r for r in loaded.runs(root) if r.id == "lea-v/random-2/default/seed0"]
    config = load_config(overrides=run.config_overrides(loaded.base))
    Trainer(config, library_for_config(config)).run(stop_after_steps=300)
    assert (run.folder / "checkpoint.pt").exists() and not (run.folder / "done.json").exists()
    gone = subprocess.run(
        [sys.executable, "-c", "import os; print(os.getpid())"], capture_output=True, text=True
    )
    lock = {"host": socket.gethostname(), "pid": int(gone.stdout)}
    (run.folder / "running.json").write_text(json.dumps(lock))
    command = [sys.executable, "-m", "adapters.cli", "sweep", str(spec), "--out", str(root)]
    second = subprocess.run([*command, "--jobs", "2", "--quiet"], capture_output=True, text=True)
    assert second.returncode == 0, second.stderr
    assert "4 runs finished now, 0 before, 0 failed" in second.stdout
    done = sorted(str(p.parent.relative_to(root)) for p in root.glob("*/*/*/*/done.json"))
    assert done == [
        "lea-v/random-2/default/seed0",
        "lea-v/random-2/default/seed1",
        "none/no-advice/default/seed0",
        "none/no-advice/default/seed1",
    ]
    # every resumed run equals the same run made in one go
    straight = tmp_path / "straight"
    assert main(["sweep", str(spec), "--out", str(straight), "--jobs", "2", "--quiet"]) == 0
    for run in done:
        assert _metrics(root / run) == _metrics(straight / run), run
    assert not list(root.glob("*/*/*/*/running.json"))
    # a third invocation finds everything finished
    third = subprocess.run([*command, "--quiet"], capture_output=True, text=True)
    assert "0 runs finished now, 4 before, 0 failed" in third.stdout

    assert main(["report", str(root), "--reps", "200"]) == 0
    report = (root / "report.md").read_text()
    assert "| none | no-advice | 2† |" in report and "| lea-v | random-2 | 2† |" in report
    for image in ("curves.png", "usage.png"):
        assert (root / image).read_bytes()[:4] == b"\x89PNG"


def test_a_run_failing_as_it_starts_is_reported_and_the_others_finish(tmp_path, capsys):
    """Fine-tuning from the random advisor passes the checks (a library of one advisor) and
    fails when the learner is built: it is not an MLP."""
    spec = tmp_path / "tiny.yaml"
    spec.write_text(
        SPEC.format(extra="  random-1: [{format: random}]")
        .replace("methods: [none, lea-v]", "methods: [none, finetune]")
        .replace("  env_id: Pendulum-v1", "  env_id: Pendulum-v1\n  advice.options.advisor: random")
        .replace("  random-2: [{format: random}, {format: random}]\n", "")
    )
    root = tmp_path / "sweep"
    assert main(["sweep", str(spec), "--out", str(root), "--jobs", "1", "--quiet"]) == 1
    captured = capsys.readouterr()
    assert "2 runs finished now, 0 before, 2 failed" in captured.out
    failed = "failed finetune/random-1/default/seed0: ValueError: advice.options.advisor='random'"
    assert failed in captured.err
    assert (root / "finetune/random-1/default/seed0/error.log").exists()
    assert main(["report", str(root), "--reps", "200"]) == 0
    missing = (
        "Runs with no evaluation yet (2), by condition: finetune/random-1/default (seeds 0, 1)"
    )
    assert missing in (root / "report.md").read_text()


def test_a_run_held_by_a_live_process_is_left_to_it(tmp_path):
    run = load_spec(_spec(tmp_path)).runs(tmp_path / "sweep")[0]
    run.folder.mkdir(parents=True)
    lock = run.folder / "running.json"
    lock.write_text(json.dumps({"host": socket.gethostname(), "pid": os.getpid()}))
    outcome = run_one(run, {})
    assert outcome.status == "busy"
    assert f"running in process {os.getpid()}" in (outcome.error or "")
    assert sorted(p.name for p in run.folder.iterdir()) == ["running.json"]  # nothing trained


def test_two_sweeps_on_one_folder_share_its_runs(tmp_path):
    spec = _spec(tmp_path)
    root = tmp_path / "sweep"
    command = [sys.executable, "-m", "adapters.cli", "sweep", str(spec), "--out", str(root)]
    both = [subprocess.Popen([*command, "--quiet"], stdout=subprocess.PIPE, text=True)]
    both.append(subprocess.Popen([*command, "--quiet"], stdout=subprocess.PIPE, text=True))
    outputs = [p.communicate(timeout=600)[0] for p in both]
    assert [p.returncode for p in both] == [0, 0]
    finished = [int(re.search(r"(\d+) runs finished now", out).group(1)) for out in outputs]
    assert sum(finished) == 4, outputs  # each run trained once, by one of the two
    assert len(list(root.glob("*/*/*/*/done.json"))) == 4
    assert not list(root.glob("*/*/*/*/running.json"))


@pytest.mark.slow
def test_the_ray_backend_gives_the_local_backends_metrics_without_a_shared_folder(tmp_path):
    """Ray tasks train in folders of their own (no file system shared with the driver); each
    run's results come back through the object store into the driver's --out. With a shared
    checkpoint folder the tasks train there instead, and the results come back the same."""
    ray = pytest.importorskip("ray")
    from adapters.sweeps.runner import run_sweep

    spec = load_spec(_spec(tmp_path))
    local = run_sweep(spec, tmp_path / "local", jobs=2, progress=False)
    ray.init(num_cpus=2, include_dashboard=False, logging_level="ERROR")
    try:
        remote = run_sweep(spec, tmp_path / "ray", progress=False, backend="ray")
        shared = run_sweep(
            spec,
            tmp_path / "ray-shared",
            progress=False,
            backend="ray",
            checkpoints=tmp_path / "shared",
        )
    finally:
        ray.shutdown()
    assert [o.status for o in local] == [o.status for o in remote] == ["done"] * 4
    assert [o.status for o in shared] == ["done"] * 4
    for run in spec.runs(tmp_path / "local"):
        for out in ("ray", "ray-shared"):
            other = tmp_path / out / run.id
            assert _metrics(run.folder) == _metrics(other), (out, run.id)
            kept = {p.name for p in other.iterdir()}
            assert {"metrics.csv", "config.json", "config.yaml", "done.json"} <= kept
            assert not kept & {"checkpoint.pt", "running.json"}  # never written to --out
        trained_in = json.loads((tmp_path / "ray" / run.id / "config.json").read_text())
        assert not trained_in["out_dir"].startswith(str(tmp_path))  # a folder of the task's
        assert (tmp_path / "shared" / run.id / "checkpoint.pt").exists()


def test_a_task_retried_with_a_shared_checkpoint_resumes_it(tmp_path):
    """What a retried Ray task does: with a checkpoint in the shared folder (its first attempt
    stopped at step 300), it resumes, and ends as the run made in one go."""
    from adapters.runs import library_for_config
    from adapters.sweeps.runner import run_elsewhere
    from advice_gym.algorithms import Trainer, load_config

    spec = load_spec(_spec(tmp_path))
    (run,) = [r for r in spec.runs(tmp_path / "out") if r.id == "lea-v/random-2/default/seed0"]
    shared = tmp_path / "shared"
    config = load_config(
        overrides={**run.config_overrides(spec.base), "out_dir": str(shared / run.id)}
    )
    Trainer(config, library_for_config(config)).run(stop_after_steps=300)
    ((outcome, resumed),) = run_elsewhere([run], spec.base, str(shared))
    assert outcome.status == "done"
    ((_, straight),) = run_elsewhere([run], spec.base, None)

    def rows(files: dict[str, bytes]) -> list[dict[str, str]]:
        table = list(csv.DictReader(files["metrics.csv"].decode().splitlines()))
        return [{k: v for k, v in row.items() if k != "steps_per_s"} for row in table]

    assert len(rows(resumed)) == 6 and rows(resumed) == rows(straight)  # every 100 steps


def test_a_baseline_run_in_one_variant_serves_every_variant(tmp_path):
    extra = "variants:\n  C=1: {advice.commitment: 1}\n  C=3: {advice.commitment: 3}\n"
    extra += 'exclude: ["none/*/C=3"]'
    spec = _spec(tmp_path, extra)
    root = tmp_path / "sweep"
    assert main(["sweep", str(spec), "--out", str(root), "--jobs", "2", "--quiet"]) == 0
    assert main(["report", str(root), "--reps", "200"]) == 0
    rows = {
        line.split(" | ")[0][2:]: line.split(" | ")
        for line in _table_lines(root / "report.md")
        if line.startswith("| lea-v") or line.startswith("| none")
    }
    assert set(rows) == {"none/C=1", "lea-v/C=1", "lea-v/C=3"}
    for label in ("lea-v/C=1", "lea-v/C=3"):
        ratio, improvement = rows[label][5], rows[label][6]
        assert ratio == "-"  # Pendulum's returns are negative: a ratio would read backwards
        assert 0.0 <= float(improvement.split()[0]) <= 1.0


def test_stacked_seeds_in_a_sweep_train_the_seeds_of_a_condition_together(tmp_path):
    from adapters.sweeps.runner import stacks
    from advice_gym.algorithms import load_config
    from advice_gym.algorithms.stacked_trainer import StackedTrainer

    spec = load_spec(_spec(tmp_path))
    root = tmp_path / "sweep"
    jobs = stacks(spec.runs(root), spec.base, seeds_per_stack=2)
    assert [[r.id for r in job] for job in jobs] == [
        ["none/no-advice/default/seed0", "none/no-advice/default/seed1"],
        ["lea-v/random-2/default/seed0", "lea-v/random-2/default/seed1"],
    ]
    with_rpl = load_spec(_spec(tmp_path, "  random-1: [{format: random}]")).model_copy(
        update={"methods": ("rpl",), "exclude": ("rpl/random-2/*",)}
    )
    assert [len(job) for job in stacks(with_rpl.runs(root), with_rpl.base, 2)] == [2]
    by_episodes = {**with_rpl.base, "max_episodes": 10}
    alone = stacks(with_rpl.runs(root), by_episodes, seeds_per_stack=2)
    assert [len(job) for job in alone] == [1, 1]  # seeds would stop at different steps
    args = ["sweep", str(_spec(tmp_path)), "--out", str(root), "--jobs", "1", "--quiet"]
    assert main([*args, "--stack-seeds", "2"]) == 0
    for job in jobs:
        summary = json.loads((job[0].folder / "done.json").read_text())
        assert summary["stacked_with"] == [job[1].id]
    # the stacked runs are those a StackedTrainer makes of the same configurations
    from adapters.runs import library_for_config

    for j, job in enumerate(jobs):
        folders = [tmp_path / f"again{j}-{i}" for i in range(len(job))]
        configs = [
            load_config(overrides={**r.config_overrides(spec.base), "out_dir": str(folder)})
            for r, folder in zip(job, folders, strict=True)
        ]
        StackedTrainer(configs, library_for_config(configs[0])).run()
        for r, folder in zip(job, folders, strict=True):
            assert _metrics(r.folder) == _metrics(folder)
    assert main([*args, "--stack-seeds", "0"]) == 2  # a user error, in one line


def test_bootstrap_intervals_are_remade_exactly_and_leave_numpys_stream_alone():
    """rliable draws its resamples from numpy's global stream: each call seeds it, then puts
    the caller's stream back."""
    import numpy as np

    pytest.importorskip("rliable")
    from rliable import metrics as rmetrics

    from adapters.sweeps.statistics import interval_estimates

    finals = {"run": np.array([963.0, 397.0, 325.0, 477.0, 1366.0])[:, None]}

    def iqm(x):
        return np.array([rmetrics.aggregate_iqm(x)])

    np.random.seed(7)
    expected_draw = np.random.rand()
    np.random.seed(7)
    intervals = [interval_estimates(finals, iqm, reps=500)[1]["run"] for _ in range(4)]
    assert np.random.rand() == expected_draw
    assert all(np.array_equal(i, intervals[0]) for i in intervals)
    low, high = intervals[0][:, 0]
    assert 325.0 <= low < rmetrics.aggregate_iqm(finals["run"]) < high <= 1366.0
    pair = {"p": (finals["run"], finals["run"] + 100.0)}
    improvements = [interval_estimates(pair, rmetrics.probability_of_improvement)[1]["p"]]
    improvements.append(interval_estimates(pair, rmetrics.probability_of_improvement)[1]["p"])
    assert np.array_equal(improvements[0], improvements[1])


RESULTS = Path(__file__).resolve().parent.parent / "docs" / "results"


def _table_lines(report: Path, table: str = "table") -> list[str]:
    """The rows of one of the report's tables (``table`` or ``checks``), header excluded."""
    text = report.read_text()
    start, end = f"<!-- --8<-- [start:{table}] -->", f"<!-- --8<-- [end:{table}] -->"
    return text[text.index(start) : text.index(end)].splitlines()[3:]


def _table_rows(report: Path, table: str = "table") -> dict[str, str]:
    """The report's rows of one of its tables (``table`` or ``checks``), by method and library."""
    return {"|".join(line.split("|")[1:3]): line for line in _table_lines(report, table)}


def test_a_folder_recorded_by_an_earlier_version_still_reports(tmp_path):
    """Fig. 3's recorded spec spells beta as ``advice.beta_a``, as runs did before the method
    options moved: its report is remade, row for row the committed one."""
    import shutil

    from adapters.sweeps.report import write_report

    folder = shutil.copytree(RESULTS / "fig3-beta", tmp_path / "fig3", dirs_exist_ok=True)
    assert "advice.beta_a" in (folder / "spec.json").read_text()
    remade = _table_rows(write_report(folder, reps=2000))
    assert remade and remade == _table_rows(RESULTS / "fig3-beta" / "report.md")


def test_a_conditions_interval_does_not_move_when_another_condition_gains_seeds(tmp_path):
    import shutil

    from adapters.sweeps.report import write_report

    source = RESULTS / "modern-advisor-quality-hopper"
    folder = shutil.copytree(source, tmp_path / "grid")
    whole = _table_rows(write_report(folder))
    for seed in (3, 4):  # the random-only condition loses two seeds
        shutil.rmtree(folder / "lea-v" / "random-only" / "default" / f"seed{seed}")
    fewer = _table_rows(write_report(folder))
    changed = {key for key in whole if whole[key] != fewer.get(key)}
    assert changed == {" lea-v | random-only "}


def test_the_report_gives_the_guided_policy_and_the_critic_check_per_condition(tmp_path):
    """Each seed's mean of its last 3 logged values; the guided IQM over the seeds that logged
    it, and the critic's columns as medians over seeds, as computed here by hand."""
    from adapters.sweeps.record import record_spec
    from adapters.sweeps.report import write_report
    from adapters.sweeps.spec import SweepSpec

    spec = SweepSpec(
        name="checks",
        methods=("none", "lea-v"),
        libraries={"strong": ({"format": "random"},)},
        seeds=(0, 1, 2, 3, 4),
        last_evaluations=3,
    )
    record_spec(spec, tmp_path, 10)
    for run in spec.runs(tmp_path):
        run.folder.mkdir(parents=True)
        s = run.seed
        lines = ["step,eval_return,eval_return_guided,eval_value_critic,eval_value_actual,q_mean"]
        for i in range(1, 6):
            guided = "" if run.method == "none" or i == 1 else str(100.0 * i + s)
            critic, actual = 10.0 * (s + 1) * i, 5.0 * (s + 1) * i  # last 3: i = 3, 4, 5
            lines.append(f"{1000 * i},{50.0 * i},{guided},{critic},{actual},{7.0 + s + i}")
        (run.folder / "metrics.csv").write_text("\n".join(lines) + "\n")
        (run.folder / "done.json").write_text("{}")
    rows = _table_rows(write_report(tmp_path, reps=200), "checks")
    cells = {key: [c.strip() for c in row.split("|")[3:-1]] for key, row in rows.items()}
    # guided, seed s: mean of 300 + s, 400 + s, 500 + s = 400 + s; the IQM of 400..404 is 402
    assert cells[" lea-v | strong "][:2] == ["5", "402.0 ± 1.4"]
    assert cells[" lea-v | strong "][2].startswith("402.0 [")
    assert cells[" none | no-advice "][:3] == ["-", "-", "-"]
    # critic, seed s: mean of 10 (s + 1) * (3, 4, 5) = 40 (s + 1), median over s = 120;
    # collected 20 (s + 1), median 60
    for key in (" lea-v | strong ", " none | no-advice "):
        assert cells[key][3:] == ["120.0", "60.0", "2.00", "2.00 [2.00, 2.00]"]


def test_the_critic_check_gives_each_seeds_own_ratio_beside_the_ratio_of_medians(tmp_path):
    """The ratio of the two medians pairs one seed's critic with another seed's return; the
    last column is each seed's own ratio, its median and range, and a seed whose collected
    return is not positive is left out of it, as computed here by hand."""
    from adapters.sweeps.record import record_spec
    from adapters.sweeps.report import write_report
    from adapters.sweeps.spec import SweepSpec

    spec = SweepSpec(
        name="ratios",
        methods=("none",),
        libraries={},
        seeds=(0, 1, 2, 3, 4, 5),
        last_evaluations=2,
    )
    record_spec(spec, tmp_path, 10)
    # each seed's (critic, collected), the same at both of its last evaluations; seed 5's
    # collected return is negative
    checked = [(250.0, 100.0), (160.0, 140.0), (200.0, 225.0), (260.0, 200.0), (130.0, 125.0)]
    checked.append((-20.0, -10.0))
    for run in spec.runs(tmp_path):
        run.folder.mkdir(parents=True)
        critic, actual = checked[run.seed]
        lines = ["step,eval_return,eval_value_critic,eval_value_actual"]
        lines += ["1000,1.0,999.0,1.0"] + [f"{t},2.0,{critic},{actual}" for t in (2000, 3000)]
        (run.folder / "metrics.csv").write_text("\n".join(lines) + "\n")
        (run.folder / "done.json").write_text("{}")
    rows = _table_rows(write_report(tmp_path, reps=200), "checks")
    cells = [c.strip() for c in rows[" none | no-advice "].split("|")[3:-1]]
    # medians over the six seeds: critic (160 + 200) / 2 = 180, collected (125 + 140) / 2 =
    # 132.5, ratio 1.36; the five seeds' own ratios 2.5, 1.143, 0.889, 1.3, 1.04: median 1.143
    assert cells[3:] == ["180.0", "132.5", "1.36", "1.14 [0.89, 2.50]"]


def test_a_run_still_training_is_in_no_table_of_the_report(tmp_path):
    """A run without ``done.json`` would set its evaluations so far beside finished runs' last
    ones: the report leaves it out, as the verdicts do, and names it with its last step."""
    from adapters.sweeps.record import record_spec
    from adapters.sweeps.report import write_report
    from adapters.sweeps.spec import SweepSpec

    seeds = (0, 1, 2, 3, 4, 5, 6, 7, 8, 9)
    spec = SweepSpec(name="training", methods=("none",), libraries={}, seeds=seeds)
    record_spec(spec, tmp_path, 10)
    for run in spec.runs(tmp_path):
        if run.seed in (6, 7, 9):  # not started
            continue
        run.folder.mkdir(parents=True)
        if run.seed == 8:  # started, not evaluated yet
            (run.folder / "metrics.csv").write_text("step,eval_return\n")
            continue
        evaluations = 3 if run.seed == 5 else 10  # seed 5 is still at 3,000 steps
        level = 900.0 if run.seed == 5 else 100.0 + run.seed
        rows = ["step,eval_return"] + [f"{1000 * i},{level}" for i in range(1, evaluations + 1)]
        (run.folder / "metrics.csv").write_text("\n".join(rows) + "\n")
        if run.seed < 5:
            (run.folder / "done.json").write_text("{}")
    report = write_report(tmp_path, reps=200)
    cells = [c.strip() for c in _table_lines(report)[0].split("|")[1:-1]]
    # seeds 0-4 end at 100-104: mean 102, std 1.4; seed 5's 900 is nowhere
    assert cells[2:4] == ["5", "102.0 ± 1.4"]
    assert (
        "Runs not finished (1), in no table or plot here: none/no-advice/default/seed5 "
        "(at step 3000)" in report.read_text()
    )
    assert (
        "Runs with no evaluation yet (4), by condition: none/no-advice/default (seeds 6-9)"
        in report.read_text()
    )


def test_the_usage_plot_stacks_its_actors_in_the_files_order_whatever_the_hash_seed():
    """The names of who acted are read in the order of ``metrics.csv``'s columns, so the usage
    plot of a published folder is the same image at every publish."""
    folder = RESULTS / "modern-walker2d-advice"
    run = folder / "lea-v" / "three" / "default" / "seed0" / "metrics.csv"
    header = run.read_text().splitlines()[0].split(",")
    expected = [c[len("acted_") :] for c in header if c.startswith("acted_")]
    assert len(expected) == 5
    script = (
        "import sys; from pathlib import Path; from adapters.sweeps.report import load_conditions; "
        "_, conditions, _ = load_conditions(Path(sys.argv[1])); "
        "print(','.join(next(c for c in conditions if c.label == 'lea-v' "
        "and c.library == 'three').usage[0]))"
    )
    for hash_seed in ("0", "1", "2"):
        env = {**os.environ, "PYTHONHASHSEED": hash_seed}
        out = subprocess.run(
            [sys.executable, "-c", script, str(folder)],
            capture_output=True,
            text=True,
            check=True,
            env=env,
        )
        assert out.stdout.strip().split(",") == expected
