"""The advice-gym command line: train with a config file and flags, bad input."""

from __future__ import annotations

import csv
import os
import subprocess
import sys
import warnings

import gymnasium as gym
import pytest
from conftest import quick_train_args

pytest.importorskip("torch")

from adapters.cli import main
from advice_gym import load_actor, save_actor
from advice_gym.algorithms import TD3
from advice_gym.algorithms.common.config import AgentConfig


def test_train_from_yaml_and_flags_prints_where_outputs_went(tmp_path, capsys):
    env = gym.make("Pendulum-v1")
    advisor = TD3(3, env.action_space, AgentConfig(hidden_sizes=(16,))).actor.to_advisor("mine")
    advisor_path = save_actor(
        tmp_path / "mine.safetensors",
        advisor,
        observation_space=env.observation_space,
        action_space=env.action_space,
    )
    config = tmp_path / "run.yaml"
    config.write_text(
        "env_id: Pendulum-v1\nagent:\n  hidden_sizes: [16, 16]\n  batch_size: 32\n"
        "  warmup_steps: 100\neval_episodes: 1\ntensorboard: true\n"
    )
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        code = main(
            [
                "train",
                "--config",
                str(config),
                "--method",
                "lea-v",
                "--steps",
                "400",
                "--set",
                "eval_every=200",
                "--advisor",
                f"{advisor_path}:native",
                "--out",
                str(tmp_path / "run"),
                "--quiet",
            ]
        )
    assert code == 0
    out = capsys.readouterr().out
    assert "metrics:" in out and str(tmp_path / "run" / "metrics.csv") in out
    rows = list(csv.DictReader((tmp_path / "run" / "metrics.csv").open()))
    assert [r["step"] for r in rows] == ["200", "400"] and "acted_mine" in rows[0]
    assert any((tmp_path / "run" / "tensorboard").iterdir())
    assert load_actor(tmp_path / "run" / "student.safetensors").metadata["training_steps"] == 400


def test_bad_configuration_exits_with_status_2(tmp_path, capsys):
    assert main(["train", "--set", "agent.batch_size=0", "--out", str(tmp_path)]) == 2
    assert "agent.batch_size" in capsys.readouterr().err
    assert main(["train", "--set", "oops"]) == 2


def _run_cli(*args: str, cwd=None) -> subprocess.CompletedProcess[str]:
    """The command line in a fresh process, as a user runs it."""
    return subprocess.run(
        [sys.executable, "-m", "adapters.cli", *args],
        capture_output=True,
        text=True,
        cwd=cwd,
        timeout=600,
    )


def test_train_on_a_source_task_from_a_fresh_process(tmp_path):
    run = _run_cli(
        "train",
        "--env-id",
        "advice_gym/HopperBigFoot-v0",
        "--method",
        "none",
        *quick_train_args(str(tmp_path / "run"), steps=200, warmup=100, hidden="[16]"),
        cwd=tmp_path,
    )
    assert run.returncode == 0, run.stderr
    assert "final evaluation return" in run.stdout
    assert run.stderr == ""  # a clean run prints no warning
    assert not (tmp_path / "MUJOCO_LOG.TXT").exists()


def test_every_task_that_advice_gym_tasks_lists_trains_from_the_command_line(tmp_path, capsys):
    """``advice-gym tasks`` lists every registered source task; each id it prints makes a task
    with the target's spaces, and one of them trains through ``advice-gym train --env-id``."""
    import gymnasium as gym

    from adapters.source_tasks import SOURCE_TASKS, make_task

    assert main(["tasks"]) == 0
    out = capsys.readouterr().out
    rows = [row.split() for row in out.splitlines()[1:] if row.startswith("advice_gym/")]
    listed = {row[0]: row[1] for row in rows}
    assert f"{len(SOURCE_TASKS)} source tasks" in out
    assert list(listed) == [task.id for task in SOURCE_TASKS]
    for task_id, target in listed.items():
        env, reference = make_task(task_id), make_task(target)
        assert env.action_space.shape == reference.action_space.shape, task_id
        assert isinstance(env.observation_space, gym.spaces.Box), task_id
        env.close()
        reference.close()
    first = next(iter(listed))
    args = ["train", "--env-id", first, "--method", "none", "--steps", "50", "--quiet"]
    assert main([*args, "--out", str(tmp_path / "run")]) == 0
    assert "final evaluation return" in capsys.readouterr().out


def test_a_clean_halfcheetah_source_task_run_prints_no_warning(tmp_path):
    """MuJoCo's settotalmass deprecation and torch's requires_grad warning are gone."""
    run = subprocess.run(
        [
            sys.executable,
            "-W",
            "error::UserWarning",
            "-m",
            "adapters.cli",
            "train",
            "--env-id",
            "advice_gym/HalfCheetahGravityHalf-v0",
            "--method",
            "lea-p",
            "--advisor",
            "random",
            *quick_train_args(str(tmp_path / "run"), steps=150, warmup=50, hidden="[16]"),
        ],
        capture_output=True,
        text=True,
        cwd=tmp_path,
        timeout=600,
    )
    assert run.returncode == 0, run.stderr
    assert "warning" not in (run.stdout + run.stderr).lower()
    assert not (tmp_path / "MUJOCO_LOG.TXT").exists()


def test_random_only_libraries_from_the_command_line(tmp_path):
    code = main(
        [
            "train",
            "--env-id",
            "Pendulum-v1",
            "--method",
            "lea-v",
            "--advisor",
            "random",
            "--advisor",
            "random",
            "--advisor",
            "random,name=noise",
            "--set",
            "advice.random_advisor=false",
            *quick_train_args(str(tmp_path / "run"), steps=200, warmup=50, hidden="[256, 256]"),
        ]
    )
    assert code == 0
    (row,) = csv.DictReader((tmp_path / "run" / "metrics.csv").open())
    assert {"acted_random-1", "acted_random-2", "acted_noise", "acted_student"} <= set(row)
    assert "acted_random" not in row


def _broken_native(tmp_path) -> str:
    path = tmp_path / "broken.safetensors"
    path.write_bytes(b"\x00" * 5)
    return str(path)


@pytest.mark.parametrize(
    ("args", "message"),
    [
        (["--advisor", "x.zip:badfmt"], "unknown format 'badfmt'"),
        (["--advisor", "/missing.zip:sb3"], "/missing.zip: does not exist"),
        (["--advisor", "x.onnx:onnx,squash=true"], "has no option 'squash'"),
        (["--advisor", "random,oops"], "KEY=VALUE"),
        (["--advisor", "BROKEN"], "broken.safetensors"),
        (["--env-id", "NoSuchTask-v0"], "NoSuchTask"),
        (["--env-id", "advice_gym/NoSuchTask-v0"], "NoSuchTask"),
        (["--config", "/missing.yaml"], "cannot read configuration /missing.yaml"),
        (["--set", "agent.batch_size=0"], "agent.batch_size"),
        (["--set", "oops"], "--set expects KEY=VALUE"),
        (["--set", "agent.bogus=1"], "agent.bogus: unknown key"),
        (["--method", "lea-v", "--set", "advice.random_advisor=false"], "needs at least 1"),
        (["--method", "finetune"], "advice.options.advisor: Field required"),
        (["--config", "LEA"], "advice.method: unknown method 'lea'; choose from none,"),
        (["--method", "lea-p", "--set", "advice.options.beta=1"], "advice.options.beta: unknown"),
        (
            ["--set", "advice.beta_a=3"],
            "advice.beta_a: unknown key; it is now advice.options.beta_a",
        ),
        (["--zoo", "Nothing"], "no shipped advisor matches 'Nothing'"),
    ],
)
def test_user_errors_are_one_line_and_status_2(tmp_path, capsys, args, message):
    args = [_broken_native(tmp_path) if a == "BROKEN" else a for a in args]
    if "LEA" in args:
        (tmp_path / "lea.yaml").write_text("advice: {method: lea}\n")
        args = [str(tmp_path / "lea.yaml") if a == "LEA" else a for a in args]
    elif "--method" not in args:
        args = [*args, "--method", "none"] if "--advisor" not in args else args
    code = main(["train", *args, "--steps", "10", "--out", str(tmp_path / "run"), "--quiet"])
    err = capsys.readouterr().err
    assert code == 2
    assert message in err
    assert len(err.strip().splitlines()) == 1 and err.startswith("advice-gym: error: ")
    assert "Traceback" not in err


def test_a_user_error_in_a_fresh_process_has_no_traceback_unless_debug(tmp_path):
    run = _run_cli("train", "--advisor", "/missing.zip:sb3", cwd=tmp_path)
    assert run.returncode == 2
    assert run.stderr.strip() == "advice-gym: error: /missing.zip: does not exist"
    debug = _run_cli("train", "--debug", "--advisor", "/missing.zip:sb3", cwd=tmp_path)
    assert debug.returncode == 1 and "Traceback" in debug.stderr


def test_a_headless_dm_control_run_prints_no_warning(tmp_path):
    pytest.importorskip("shimmy")
    env = {k: v for k, v in os.environ.items() if k not in ("MUJOCO_GL", "DISPLAY")}
    run = subprocess.run(
        [
            sys.executable,
            "-m",
            "adapters.cli",
            "train",
            "--env-id",
            "dm_control/cartpole-balance-v0",
            "--method",
            "none",
            *quick_train_args(tmp_path / "run", steps=60, warmup=30),
        ],
        capture_output=True,
        text=True,
        cwd=tmp_path,
        env=env,
        timeout=600,
    )
    assert run.returncode == 0, run.stderr
    assert run.stderr == "" and "warning" not in run.stdout.lower()
