"""What a new user tripped over, each scenario as it was reported, and what it does now.

The numbers in the test names follow the report: 1-3 results that could silently lie, 4-7 runs
that were hard to read, resume or extend, 8-10 options that did nothing and help that hid
defaults.
"""

from __future__ import annotations

import csv
import json
import signal
import subprocess
import sys
import time
from pathlib import Path

import gymnasium as gym
import numpy as np
import pytest
import yaml

pytest.importorskip("torch")

from adapters.cli import main
from adapters.sweeps.runner import run_one
from adapters.sweeps.spec import load_spec
from advice_gym import CallableAdvisor, GuidedEnv
from advice_gym.algorithms import Trainer, load_config
from advice_gym.algorithms.trainer import TrainingInterrupted

TINY = {
    "env_id": "Pendulum-v1",
    "agent.hidden_sizes": [16],
    "agent.batch_size": 32,
    "agent.warmup_steps": 100,
    "eval_every": 100,
    "eval_episodes": 1,
    "tensorboard": False,
}
"""A training run of a second or two."""

TRAIN = [
    "train",
    "--env-id",
    "Pendulum-v1",
    "--method",
    "none",
    "--quiet",
    "--set",
    "agent.hidden_sizes=[16]",
    "--set",
    "agent.batch_size=32",
    "--set",
    "agent.warmup_steps=100",
    "--set",
    "eval_every=100",
    "--set",
    "eval_episodes=1",
    "--set",
    "tensorboard=false",
]


def _spec(tmp_path: Path, **changes: object) -> Path:
    spec = {
        "name": "tiny",
        "base": {**TINY, "total_steps": 200},
        "methods": ["none", "lea-v"],
        "libraries": {"one": [{"format": "random"}]},
        "seeds": [0],
    }
    for key, value in changes.items():
        if key.startswith("base."):
            spec["base"][key[5:]] = value  # type: ignore[index]
        else:
            spec[key] = value
    path = tmp_path / "spec.yaml"
    path.write_text(yaml.safe_dump(spec))
    return path


def _error(capsys: pytest.CaptureFixture[str]) -> str:
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and "Traceback" not in err, err
    return err


# ---------------------------------------------------------------- 1-3: results that could lie
def test_1_a_spec_with_other_steps_cannot_rerun_into_its_folder(tmp_path, capsys):
    out = tmp_path / "runs"
    assert main(["sweep", str(_spec(tmp_path)), "--out", str(out), "--jobs", "1", "--quiet"]) == 0
    recorded = (out / "spec.json").read_text()
    changed = _spec(tmp_path, **{"base.total_steps": 300})
    assert main(["sweep", str(changed), "--out", str(out), "--jobs", "1", "--quiet"]) == 2
    err = _error(capsys)
    assert "none/no-advice/default/seed0 was made with another configuration (total_steps)" in err
    assert (out / "spec.json").read_text() == recorded  # never rewritten under its runs
    # a new seed leaves the existing runs as they were: it is added
    more = _spec(tmp_path, seeds=[0, 1])
    assert main(["sweep", str(more), "--out", str(out), "--jobs", "1", "--quiet"]) == 0
    assert "2 runs finished now, 2 before" in capsys.readouterr().out
    history = (out / "spec-history.jsonl").read_text().splitlines()
    assert len(history) == 2 and json.loads(history[1])["runs_added"] == 2


def test_1_the_pre_registration_cannot_change_under_results(tmp_path, capsys):
    out = tmp_path / "runs"
    assert main(["sweep", str(_spec(tmp_path)), "--out", str(out), "--jobs", "1", "--quiet"]) == 0
    moved = _spec(tmp_path, threshold=300.0)
    assert main(["sweep", str(moved), "--out", str(out), "--dry-run"]) == 2
    err = _error(capsys)
    assert "threshold: None there, 300.0 now" in err and "new --out" in err


@pytest.mark.parametrize(
    ("change", "message"),
    [
        ({"base.total_stepz": 300}, "seed0: invalid configuration: total_stepz: unknown key"),
        ({"base.env_id": "NoSuchTask-v0"}, "env_id 'NoSuchTask-v0'"),
        (
            {"libraries": {"one": [{"format": "native", "path": "missing.safetensors"}]}},
            "lea-v/one/default/seed0: library 'one': missing.safetensors: does not exist",
        ),
    ],
)
def test_2_dry_run_checks_every_run_before_anything_runs(tmp_path, capsys, change, message):
    out = tmp_path / "runs"
    assert main(["sweep", str(_spec(tmp_path, **change)), "--out", str(out), "--dry-run"]) == 2
    err = _error(capsys)
    assert message in err and str(out) in err
    assert main(["sweep", str(_spec(tmp_path, **change)), "--out", str(out), "--quiet"]) == 2
    assert message in _error(capsys)
    assert not list(out.glob("**/metrics.csv"))  # nothing ran


def test_2_a_failing_runs_summary_keeps_its_cause(tmp_path):
    (run,) = load_spec(_spec(tmp_path, methods=["none"])).runs(tmp_path / "runs")
    outcome = run_one(run, {**TINY, "total_steps": 200, "agent.batch_size": 0})
    assert outcome.status == "failed"
    assert outcome.error is not None and "agent.batch_size: must be greater than" in outcome.error


def test_3_report_refuses_a_missing_folder_and_bad_reps(tmp_path, capsys):
    missing = tmp_path / "nowhere"
    assert main(["report", str(missing)]) == 2
    assert "no such folder" in _error(capsys) and not missing.exists()
    for reps in ("0", "-5"):
        assert main(["report", str(tmp_path), "--reps", reps]) == 2
        assert f"--reps must be at least 1 (bootstrap resamples), got {reps}" in _error(capsys)


# ---------------------------------------------------------------- 4-7: reading, resuming, extending
def test_4_train_writes_its_resolved_configuration_and_report_reads_one_run(tmp_path, capsys):
    out = tmp_path / "run"
    assert main([*TRAIN, "--steps", "300", "--out", str(out)]) == 0
    written = yaml.safe_load((out / "config.yaml").read_text())
    assert written["total_steps"] == 300 and written["agent"]["hidden_sizes"] == [16]
    assert (
        load_config(overrides=written).model_dump() == load_config(overrides=written).model_dump()
    )
    capsys.readouterr()
    assert main(["report", str(out)]) == 0
    report = (out / "report.md").read_text()
    assert "Final return:" in report and "| 300 |" in report and "critic's value" in report
    assert (out / "curves.png").stat().st_size > 0 and (out / "usage.png").stat().st_size > 0


def test_5_the_same_command_twice_says_complete_and_a_mismatch_names_its_key(tmp_path, capsys):
    out = tmp_path / "run"
    command = [*TRAIN, "--steps", "300", "--out", str(out)]
    assert main(command) == 0
    assert "starting" in capsys.readouterr().out
    assert main(command) == 0
    captured = capsys.readouterr()
    assert "already complete (300 steps)" in captured.out and captured.err == ""
    assert "already complete: nothing to train" in captured.out
    assert main([*command, "--set", "agent.tau=0.01"]) == 2
    err = _error(capsys)
    assert "agent.tau (0.005 there, 0.01 now)" in err and "--restart" in err


def test_5_the_default_folder_is_named_after_env_method_and_seed():
    assert str(load_config(overrides={"seed": 3}).out_dir) == "runs/Hopper-v5-lea-v-seed3"
    none = load_config(overrides={"advice.method": "none", "env_id": "Pendulum-v1"})
    assert str(none.out_dir) == "runs/Pendulum-v1-none-seed0"


def test_6_more_steps_continue_a_finished_run_exactly_as_a_longer_run(tmp_path):
    longer = Trainer(load_config(overrides={**TINY, "total_steps": 700, "out_dir": tmp_path / "a"}))
    straight = longer.run()
    short = load_config(overrides={**TINY, "total_steps": 500, "out_dir": tmp_path / "b"})
    Trainer(short).run()
    continued_trainer = Trainer(short.model_copy(update={"total_steps": 700}))
    said: list[str] = []
    continued = continued_trainer.run(announce=said.append)
    assert "continuing a run finished at 500 steps to 700" in said[0]
    assert continued.steps == straight.steps == 700

    def rows(folder: str) -> list[dict[str, str]]:
        with (tmp_path / folder / "metrics.csv").open() as handle:
            return [
                {k: v for k, v in row.items() if k != "steps_per_s"}
                for row in csv.DictReader(handle)
            ]

    assert rows("b") == rows("a")
    for name, value in straight_params(longer).items():
        assert np.array_equal(value, straight_params(continued_trainer)[name]), name


def straight_params(trainer: Trainer) -> dict[str, np.ndarray]:
    return {k: v.detach().numpy() for k, v in trainer.agent.actor.state_dict().items()}


def test_7_ctrl_c_before_the_first_checkpoint_says_nothing_was_kept(tmp_path):
    class Interrupt(gym.Wrapper):  # Ctrl-C at the 150th step
        steps = 0

        def step(self, action):
            Interrupt.steps += 1
            if Interrupt.steps == 150:
                raise KeyboardInterrupt
            return self.env.step(action)

    config = load_config(
        overrides={**TINY, "total_steps": 500, "eval_every": 400, "out_dir": tmp_path / "run"}
    )
    trainer = Trainer(config, env_factory=lambda: Interrupt(gym.make("Pendulum-v1")))
    with pytest.raises(TrainingInterrupted) as caught:
        trainer.run()
    message = str(caught.value)
    assert "interrupted at step 149; no checkpoint yet" in message
    assert "keeps only config.yaml" in message and "metrics.csv" not in message
    assert sorted(p.name for p in (tmp_path / "run").iterdir()) == ["config.yaml"]


def test_7_ctrl_c_on_the_command_line_says_what_was_kept(tmp_path):
    out = tmp_path / "run"
    process = subprocess.Popen(
        [sys.executable, "-m", "advice_gym", *TRAIN, "--steps", "100000", "--out", str(out)],
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
        cwd=tmp_path,
        # a shell's background jobs ignore SIGINT, and a child inherits that: undo it
        preexec_fn=lambda: signal.signal(signal.SIGINT, signal.SIG_DFL),
    )
    assert process.stdout is not None
    assert "starting" in process.stdout.readline()  # the run has begun
    time.sleep(1.0)
    process.send_signal(signal.SIGINT)
    err = process.communicate(timeout=120)[1]
    assert process.returncode == 130
    assert "no checkpoint yet (the first comes after step 10000)" in err
    assert "Traceback" not in err


# ---------------------------------------------------------------- 8-10: options and help
def test_8_advisors_given_to_a_method_without_advice_are_an_error(tmp_path, capsys):
    out = str(tmp_path / "run")
    assert main([*TRAIN, "--zoo", "ddpg-Hopper-strong", "--steps", "10", "--out", out]) == 2
    assert "method 'none' uses no advisors, but 1 were given (ddpg-Hopper-strong)" in _error(capsys)
    assert main([*TRAIN, "--advisor", "random", "--steps", "10", "--out", out]) == 2
    assert "uses no advisors" in _error(capsys)


def test_8_zoo_list_filters_and_zoo_build_asks_for_all(capsys):
    assert main(["zoo", "list", "Hopper-strong"]) == 0
    listed = capsys.readouterr().out
    assert "ddpg-Hopper-strong" in listed and "ddpg-Hopper-weak" not in listed
    assert main(["zoo", "list", "NoSuchAdvisor"]) == 2
    assert "no shipped advisor matches 'NoSuchAdvisor'" in _error(capsys)
    assert main(["zoo", "build", "--into", "unused"]) == 2
    assert "needs recipe names, or --all" in _error(capsys)


@pytest.mark.parametrize(
    ("command", "shown"),
    [
        (["train"], ["(default: Hopper-v5)", "(default: 100000)", "(default: 0)", "--preset"]),
        (["train"], ["runs/<env>-<method>-seed<N>", "(default: lea-v)", "(default: modern)"]),
        (["report"], ["(default: 2000)"]),
        (["sweep"], ["(default: local)", "(default: 1)", "--only"]),
        (["zoo"], ["(default: list)", "(default: runs/zoo)", "list: the shipped advisors"]),
    ],
)
def test_9_every_help_shows_its_defaults(capsys, command, shown):
    with pytest.raises(SystemExit):
        main([*command, "--help"])
    text = " ".join(capsys.readouterr().out.split())
    for item in shown:
        assert item in text, item


def test_9_version_the_preset_flag_and_python_m_advice_gym(tmp_path, capsys):
    with pytest.raises(SystemExit):
        main(["--version"])
    assert capsys.readouterr().out.startswith("advice-gym 0.")
    out = tmp_path / "run"
    assert main([*TRAIN, "--preset", "authors", "--steps", "100", "--out", str(out)]) == 0
    assert yaml.safe_load((out / "config.yaml").read_text())["agent"]["optimizer"] == "rmsprop"
    run = subprocess.run(
        [sys.executable, "-m", "advice_gym", "zoo", "list", "Hopper-strong"],
        capture_output=True,
        text=True,
        timeout=300,
    )
    assert run.returncode == 0 and "ddpg-Hopper-strong" in run.stdout


def test_10_messages_share_one_wording_without_pydantic_prefixes(tmp_path, capsys):
    out = str(tmp_path / "run")
    assert main([*TRAIN, "--set", "agent.dropout=0.1", "--out", out]) == 2
    train_error = _error(capsys)
    assert "agent.dropout: unknown key" in train_error and "Extra inputs" not in train_error
    assert main([*TRAIN, "--set", "agent.hidden_sizes=[0]", "--steps", "10", "--out", out]) == 2
    error = _error(capsys)
    assert "agent: hidden_sizes must be positive, got [0]" in error and "Value error" not in error
    spec = _spec(tmp_path, methods=["nope"])
    assert main(["sweep", str(spec), "--dry-run"]) == 2
    error = _error(capsys)
    assert "methods: unknown method 'nope'; choose from none," in error
    assert "Value error" not in error


def test_10_a_negative_seed_is_named(tmp_path, capsys):
    assert main([*TRAIN, "--seed", "-1", "--out", str(tmp_path / "run")]) == 2
    assert "seed: must be greater than or equal to 0 (got -1)" in _error(capsys)


def test_10_one_advisor_outside_a_list_and_commit_before_reset(hopper):
    advisor = CallableAdvisor(lambda obs: np.zeros((len(obs), 3)), name="idle")
    with pytest.raises(ValueError, match=r"takes a list of advisors, got one CallableAdvisor"):
        GuidedEnv(hopper, advisor)  # type: ignore[arg-type]
    env = GuidedEnv(hopper, [advisor])
    with pytest.raises(ValueError, match=r"commit\(\) before reset\(\)"):
        env.commit(0)
    env.reset(seed=0)
    env.commit("idle")
    env.commit(-1)  # AGENT: cancel, as request_commitments does
    assert env.committed_advisor is None
    _, _, _, _, info = env.step(env.action_space.sample())
    assert int(info["acted_by"]) == -1


def test_10_the_training_bar_shows_one_rate(tmp_path):
    run = subprocess.run(
        [
            sys.executable,
            "-m",
            "advice_gym",
            *[a for a in TRAIN if a != "--quiet"],
            "--steps",
            "300",
            "--out",
            str(tmp_path / "run"),
        ],
        capture_output=True,
        text=True,
        timeout=300,
    )
    assert run.returncode == 0, run.stderr
    assert "step/s" in run.stderr and "steps_per_s" not in run.stderr


def test_10_the_sweep_bar_counts_steps_across_runs(tmp_path):
    from adapters.sweeps.runner import _StepProgress

    runs = load_spec(_spec(tmp_path)).runs(tmp_path / "runs")
    bar = _StepProgress(runs, {**TINY, "total_steps": 200}, enabled=False)
    assert bar.bar.total == 400  # environment steps: 2 runs of 200
    bar.close()


def test_10_a_mistyped_argument_is_one_line_with_where_the_help_is(capsys):
    with pytest.raises(SystemExit) as exit_:
        main(["sweep", "spec.yaml", "--jobs", "two"])
    assert exit_.value.code == 2
    error = _error(capsys)
    assert error == (
        "advice-gym sweep: error: argument --jobs: invalid int value: 'two' "
        "(see advice-gym sweep --help)"
    )
    with pytest.raises(SystemExit):
        main(["sweep", "spec.yaml", "--seeds", "3-1"])
    assert "'3-1': a range runs from low to high" in _error(capsys)


def test_6_only_and_seeds_train_exactly_the_runs_asked_for(tmp_path, capsys):
    spec, out = _spec(tmp_path, seeds=[0, 1, 2]), tmp_path / "runs"
    asked = ["--only", "lea-v/*", "--seeds", "1-2"]
    assert main(["sweep", str(spec), "--out", str(out), *asked, "--dry-run"]) == 0
    listed = capsys.readouterr().out.splitlines()
    assert listed[:2] == ["lea-v/one/default/seed1", "lea-v/one/default/seed2"]
    assert "6 runs under" in listed[2]  # all six were checked
    assert main(["sweep", str(spec), "--out", str(out), *asked, "--jobs", "1", "--quiet"]) == 0
    assert "2 runs finished now, 0 before" in capsys.readouterr().out
    done = sorted(str(p.parent.relative_to(out)) for p in out.glob("**/done.json"))
    assert done == ["lea-v/one/default/seed1", "lea-v/one/default/seed2"]
    assert main(["sweep", str(spec), "--out", str(out), "--seeds", "0,5", "--quiet"]) == 2
    assert _error(capsys).endswith("--seeds 5 not in the spec; its seeds: 0, 1, 2")
