"""The advice-gym command line: train with a config file and flags, bad input."""

from __future__ import annotations

import csv
import warnings

import gymnasium as gym
import pytest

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
