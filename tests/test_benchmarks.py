"""The learning-parity benchmark runs end to end on a small task and reports both libraries."""

from __future__ import annotations

import json
import os
import runpy
import subprocess
import sys
from pathlib import Path

import pytest

from adapters.sweeps.machine import describe_machine

pytest.importorskip("stable_baselines3")
pytest.importorskip("rliable")

SCRIPT = Path(__file__).resolve().parents[1] / "benchmarks" / "learning_parity.py"


def test_learning_parity_trains_both_libraries_and_evaluates_them_alike(tmp_path):
    published = tmp_path / "published"
    command = [sys.executable, str(SCRIPT), "--envs", "Pendulum-v1", "--algorithms", "td3"]
    command += ["--steps", "1200", "--snapshot-every", "600", "--eval-episodes", "2"]
    command += ["--seeds", "0", "--jobs", "2", "--last", "1", "--into", str(published)]
    ours_only = subprocess.run(
        [*command, "--libraries", "ours", "--out", str(tmp_path / "first")],
        capture_output=True,
        text=True,
        timeout=600,
    )
    assert ours_only.returncode == 0, ours_only.stderr
    assert not (published / "Pendulum-v1/td3/sb3").exists()
    ours = published / "Pendulum-v1/td3/ours/seed0"
    assert sorted(f.name for f in ours.iterdir()) == ["metrics.csv", "run.json"]
    record = json.loads((ours / "run.json").read_text())
    assert record["machine"] == describe_machine()
    assert record["machine"].endswith(f", {os.cpu_count()} cores")
    recorded = record["hyperparameters"]
    assert (recorded["n_critics"], recorded["policy_delay"], recorded["target_policy_noise"]) == (
        2,
        2,
        0.2,
    )
    # A fresh --out resumes from what was published: ours is not trained again.
    command += ["--out", str(tmp_path / "second")]
    done = subprocess.run(command, capture_output=True, text=True, timeout=600)
    assert done.returncode == 0, done.stderr
    assert done.stdout.count("skipped:") == 1 and done.stdout.count("done:") == 1
    assert not (tmp_path / "second/Pendulum-v1/td3/ours").exists()
    returns = {}
    for library in ("ours", "sb3"):
        rows = (published / f"Pendulum-v1/td3/{library}/seed0/metrics.csv").read_text()
        assert rows.splitlines()[0] == "step,eval_return,eval_length"  # Pendulum has no x
        assert [line.split(",")[0] for line in rows.splitlines()[1:]] == ["600", "1200"]
        assert [line.split(",")[2] for line in rows.splitlines()[1:]] == ["200.0", "200.0"]
        returns[library] = [float(line.split(",")[1]) for line in rows.splitlines()[1:]]
    report = (published / "report.md").read_text()
    assert (
        "| Pendulum-v1 | td3 | ours | 1 |" in report and "| Pendulum-v1 | td3 | sb3 | 1 |" in report
    )
    assert "--envs Pendulum-v1 --algorithms td3 --seeds 0 --steps 1200 --last 1`" in report
    assert "| task | algorithm | library | 600 | 1,200 |" in report
    for library, (at_600, at_1200) in returns.items():  # one seed: its IQM and CI are its value
        cells = [f"{x:.0f} [{x:.0f}, {x:.0f}]" for x in (at_600, at_1200)]
        assert f"| Pendulum-v1 | td3 | {library} | {' | '.join(cells)} |" in report
    assert "| Pendulum-v1 | td3 | sb3 | 200 | - |" in report  # episode length, no distance
    assert (published / "curves.png").read_bytes()[:4] == b"\x89PNG"
    again = subprocess.run(command, capture_output=True, text=True, timeout=600)
    assert again.stdout.count("skipped:") == 2  # resumable: finished runs are not redone
    assert (published / "report.md").read_text() == report  # the bootstrap is seeded
    broken = [*command[:3], "Pendulum-v1", "NoSuchTask-v0", *command[4:]]
    failing = subprocess.run(broken, capture_output=True, text=True, timeout=600)
    assert failing.returncode == 1 and "2 run(s) failed" in failing.stderr
    assert failing.stdout.count("skipped:") == 2 and failing.stdout.count("failed: ") == 2
    assert "report:" in failing.stdout  # the runs that failed do not hide the others


def test_reevaluating_fills_in_columns_only_when_the_returns_come_out_as_recorded(tmp_path):
    command = [sys.executable, str(SCRIPT), "--envs", "Pendulum-v1", "--algorithms", "td3"]
    command += ["--steps", "1100", "--snapshot-every", "550", "--eval-episodes", "2"]
    command += ["--seeds", "3", "--libraries", "sb3", "--jobs", "1", "--last", "1"]
    command += ["--out", str(tmp_path)]

    def run(*extra: str) -> subprocess.CompletedProcess[str]:
        return subprocess.run([*command, *extra], capture_output=True, text=True, timeout=600)

    assert run().returncode == 0
    metrics = tmp_path / "Pendulum-v1/td3/sb3/seed3/metrics.csv"
    report = tmp_path / "report.md"
    complete = metrics.read_text()
    older = "".join(line.rsplit(",", 1)[0] + "\n" for line in complete.splitlines())
    metrics.write_text(older)  # as recorded before the episode length was kept
    assert run("--report-only").returncode == 0
    assert "| Pendulum-v1 | td3 | sb3 | - | - |" in report.read_text()
    again = run("--reevaluate")
    assert again.returncode == 0 and "reevaluated: " in again.stdout, again.stderr
    assert metrics.read_text() == complete
    assert "| Pendulum-v1 | td3 | sb3 | 200 | - |" in report.read_text()
    step, recorded, _ = complete.splitlines()[1].split(",")
    tampered = complete.replace(f"{step},{recorded},", f"{step},{float(recorded) + 1},")
    metrics.write_text(tampered)
    refused = run("--reevaluate")
    assert refused.returncode == 1 and "differ from those recorded" in refused.stdout
    assert metrics.read_text() == tampered  # nothing rewritten


def test_the_report_compares_libraries_only_with_two_seeds_of_each(tmp_path):
    benchmark = runpy.run_path(str(SCRIPT), run_name="learning_parity_script")
    finals = {"ours": [10.0, 20.0, 30.0], "sb3": [5.0, 15.0]}  # P(ours > SB3) = 5 / 6
    for library, returns in finals.items():
        for seed, final in enumerate(returns):
            folder = tmp_path / f"Hopper-v5/td3/{library}/seed{seed}"
            folder.mkdir(parents=True)
            rows = [f"{step},{final - 100 + step},50.0,1.5" for step in (10, 20, 100)]
            metrics = "step,eval_return,eval_length,eval_x_distance\n" + "\n".join(rows)
            (folder / "metrics.csv").write_text(metrics + "\n")
            (folder / "run.json").write_text(json.dumps({"train_seconds": 60.0 * (seed + 1)}))
    record = tmp_path / "Hopper-v5/td3/ours/seed2/run.json"  # trained on another machine
    record.write_text(json.dumps({"train_seconds": 90.0, "machine": "CPU X, model 7, 2 cores"}))
    report = benchmark["report"](tmp_path, 1).read_text()
    assert "| Hopper-v5 | td3 | ours | 3 | 10, 20, 30 | 20 ± 8 | 20 [10, 30] | 0.83 [" in report
    assert "| Hopper-v5 | td3 | sb3 | 2 | 5, 15 | 10 ± 5 | 10 [5, 15] |  |\n" in report
    # Times are kept apart by machine, never averaged across machines.
    assert "| Hopper-v5 | td3 | ours | CPU X, model 7, 2 cores | 2 | 1.5 |" in report
    assert "| Hopper-v5 | td3 | ours | not recorded | 0, 1 | 1.0, 2.0 |" in report
    assert "| Hopper-v5 | td3 | sb3 | not recorded | 0, 1 | 1.0, 2.0 |" in report
    for seed in (1, 2):  # one seed of ours left: no comparison
        for name in ("metrics.csv", "run.json"):
            (tmp_path / f"Hopper-v5/td3/ours/seed{seed}/{name}").unlink()
    report = benchmark["report"](tmp_path, 1).read_text()
    assert "| Hopper-v5 | td3 | ours | 1 | 10 | 10 ± 0 | 10 [10, 10] | - |\n" in report
    assert "CPU X" not in report


def test_both_libraries_train_ddpg_as_td3_without_its_three_changes(tmp_path):
    benchmark = runpy.run_path(str(SCRIPT), run_name="learning_parity_script")
    td3, ddpg = (benchmark["hyperparameters"](a) for a in ("td3", "ddpg"))
    assert {k for k in td3 if td3[k] != ddpg[k]} == {
        "n_critics",
        "policy_delay",
        "target_policy_noise",
    }
    for algorithm, hp in (("td3", td3), ("ddpg", ddpg)):
        run = benchmark["ParityRun"]("Pendulum-v1", algorithm, "ours", 0, 2000, 1000, 1, tmp_path)
        agent = benchmark["ours_config"](run).agent
        sb3 = benchmark["sb3_model"](run)
        trained = [
            (agent.n_critics, agent.policy_delay, agent.target_policy_noise),
            (sb3.critic.n_critics, sb3.policy_delay, sb3.target_policy_noise),
        ]
        assert trained == [(hp["n_critics"], hp["policy_delay"], hp["target_policy_noise"])] * 2
        assert (agent.batch_size, sb3.batch_size) == (hp["batch_size"],) * 2
    assert ddpg["n_critics"] == ddpg["policy_delay"] == 1 and ddpg["target_policy_noise"] == 0


def test_the_parity_sweep_spec_trains_what_the_benchmark_trains(tmp_path):
    """``experiments/learning-parity.yaml`` is our side of the benchmark: the same runs with the
    same task, seed, length and learner settings."""
    from adapters.sweeps.runner import run_one
    from adapters.sweeps.spec import load_spec
    from advice_gym.algorithms import load_config

    benchmark = runpy.run_path(str(SCRIPT), run_name="learning_parity_script")
    spec = load_spec(SCRIPT.parents[1] / "experiments" / "learning-parity.yaml")
    runs = spec.runs(tmp_path)
    assert len(runs) == 2 * 2 * 5
    for run in runs:
        ours = load_config(overrides=run.config_overrides(spec.base))
        algorithm, env_id = run.variant.split("-", 1)
        parity_run = benchmark["ParityRun"](
            env_id, algorithm, "ours", run.seed, 100_000, 10_000, 10, tmp_path
        )
        expected = benchmark["ours_config"](parity_run)
        assert (ours.env_id, ours.seed, ours.total_steps) == (env_id, run.seed, 100_000)
        assert ours.agent == expected.agent, run.id
        assert ours.advice.method == expected.advice.method == "none"
    short = {**spec.base, "total_steps": 300, "eval_every": 300, "eval_episodes": 1}
    short["agent"] = {**spec.base["agent"], "warmup_steps": 100, "batch_size": 32}
    walker_td3 = next(r for r in runs if r.variant == "td3-Walker2d-v5")
    outcome = run_one(walker_td3, {**short, "tensorboard": False})
    assert outcome.status == "done", outcome.error


def test_the_stacked_seeds_benchmark_prints_its_table():
    script = SCRIPT.parent / "stacked_seeds.py"
    # 200 timed steps: 20 updates took less than the timing noise of the random steps on a
    # fast CPU beside other processes, and the script refuses to report such a rate
    command = [sys.executable, str(script), "--steps", "200", "--warmup", "300", "--stack", "2"]
    done = subprocess.run(command, capture_output=True, text=True, timeout=600)
    assert done.returncode == 0, done.stderr
    rows = [line for line in done.stdout.splitlines() if line.startswith("| ")][1:]
    names = [row.split("|")[1].strip() for row in rows]
    assert names == [
        "Stable-Baselines3 DDPG, 1 seed per process",
        "advice-gym DDPG, 1 seed per process",
        "advice-gym DDPG, 2 stacked seeds per process",
    ]
    assert float(rows[0].split("|")[3]) == 1.0  # the ratios are to SB3's row
    assert all(float(row.split("|")[2]) > 0 for row in rows)


def test_the_targets_benchmark_judges_each_target():
    script = SCRIPT.parent / "targets.py"
    command = [sys.executable, str(script), "--steps", "60", "--warmup", "300", "--updates", "3"]
    done = subprocess.run(command, capture_output=True, text=True, timeout=900)
    assert done.returncode == 0, done.stderr
    tables = [line for line in done.stdout.splitlines() if line.startswith("| ")]
    targets = [
        row.split("|")[1:-1]
        for row in tables
        if row.split("|")[1].strip()[:2] in {"1.", "2.", "3.", "4."}
    ]
    assert [t[0].strip()[:2] for t in targets] == ["1.", "1.", "2.", "2.", "3.", "4."]
    verdicts = [t[3].strip() for t in targets]
    assert all(v in {"met", "not met"} for v in verdicts[:4])
    assert verdicts[4].endswith("x fewer") and verdicts[5] in {"met", "not met"}
    assert "Hopper-v5: 290 outside [302, 514]" in targets[5][2]  # the committed stacked rerun
    before, after = (float(x) for x in targets[4][2].split("->"))
    assert before > 0 and after > 0  # CPU-hours of the modern grids, from their specs


def test_our_seeds_train_stacked_and_are_recorded_so(tmp_path):
    benchmark = runpy.run_path(str(SCRIPT), run_name="learning_parity_script")
    make = benchmark["ParityRun"]
    runs = [
        make(env, "td3", library, seed, 1100, 550, 2, tmp_path)
        for seed in (0, 1, 2)
        for env in ("Hopper-v5", "Walker2d-v5")
        for library in ("ours", "sb3")
    ]
    jobs = benchmark["jobs_of"](runs, 2)
    shapes = [(job[0].env_id, job[0].library, [r.seed for r in job]) for job in jobs]
    assert shapes == [
        ("Hopper-v5", "ours", [0, 1]),
        ("Hopper-v5", "sb3", [0]),
        ("Walker2d-v5", "ours", [0, 1]),
        ("Walker2d-v5", "sb3", [0]),
        ("Hopper-v5", "sb3", [1]),
        ("Walker2d-v5", "sb3", [1]),
        ("Hopper-v5", "ours", [2]),
        ("Hopper-v5", "sb3", [2]),
        ("Walker2d-v5", "ours", [2]),
        ("Walker2d-v5", "sb3", [2]),
    ]
    command = [sys.executable, str(SCRIPT), "--envs", "Pendulum-v1", "--algorithms", "td3"]
    command += ["--steps", "1100", "--snapshot-every", "550", "--eval-episodes", "2"]
    command += ["--seeds", "0", "1", "--libraries", "ours", "--jobs", "1", "--last", "1"]
    command += ["--stack-seeds", "2", "--out", str(tmp_path / "parity")]
    done = subprocess.run(command, capture_output=True, text=True, timeout=600)
    assert done.returncode == 0, done.stderr
    assert done.stdout.count("done: ") == 1  # one job, both seeds
    finals = []
    for seed, other in ((0, 1), (1, 0)):
        folder = tmp_path / "parity" / "Pendulum-v1" / "td3" / "ours" / f"seed{seed}"
        assert json.loads((folder / "run.json").read_text())["stacked_with_seeds"] == [other]
        finals.append((folder / "metrics.csv").read_text())
    assert finals[0] != finals[1]  # each seed its own run
    again = subprocess.run(command, capture_output=True, text=True, timeout=600)
    assert again.stdout.count("skipped: ") == 1  # finished seeds are not trained again


def test_the_hand_written_update_equals_autograds():
    torch = pytest.importorskip("torch")
    import gymnasium as gym
    import numpy as np

    from advice_gym.algorithms import TD3, AgentConfig

    threads = torch.get_num_threads()
    try:
        variants = runpy.run_path(str(SCRIPT.parent / "update_variants.py"), run_name="variants")
    finally:
        torch.set_num_threads(threads)  # the script runs on one thread; the suite goes on
    rng = np.random.default_rng(3)
    buffer = variants["filled_buffer"](rng, 1000)
    space = gym.spaces.Box(-1.0, 1.0, (3,))
    torch.manual_seed(0)
    eager = TD3(11, space, AgentConfig(hidden_sizes=(64, 64)))
    torch.manual_seed(0)
    by_hand = TD3(11, space, AgentConfig(hidden_sizes=(64, 64)))
    update = variants["handwritten_update"](by_hand, rows=32)
    initial = eager.actor.net[0].weight.detach().clone()
    for _ in range(5):
        batch = buffer.sample(32, rng)
        metrics = eager.update(batch)
        critic_loss, actor_loss = update(batch)
        assert critic_loss == pytest.approx(metrics["critic_loss"], rel=1e-5)
        assert actor_loss == pytest.approx(metrics["actor_loss"], rel=1e-5)
    assert by_hand.updates == eager.updates == 5
    for name in ("actor", "critic", "actor_target", "critic_target"):
        ours, theirs = getattr(by_hand, name).state_dict(), getattr(eager, name).state_dict()
        for key, value in theirs.items():
            torch.testing.assert_close(ours[key], value, rtol=1e-5, atol=1e-5)
    assert not torch.equal(eager.actor.net[0].weight, initial)  # the updates moved it
    with pytest.raises(ValueError, match="DDPG's"):
        variants["handwritten_update"](TD3(11, space, AgentConfig(algorithm="td3")))
