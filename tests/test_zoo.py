"""The zoo: its manifest, and remaking an entry from its recipe with one command."""

from __future__ import annotations

import hashlib
import json

import pytest

pytest.importorskip("torch")

import advice_gym.zoo as zoo
from adapters.cli import main
from advice_gym import load_actor


def test_every_manifest_entry_matches_its_shipped_file():
    for entry in zoo.read_manifest():
        path = zoo.ZOO_DIR / entry["file"]
        assert hashlib.sha256(path.read_bytes()).hexdigest() == entry["sha256"], entry["file"]
        assert entry["recipe"] in zoo.recipe_files()
        assert entry["command"] == f"advice-gym zoo build {entry['recipe']} --into advice_gym/zoo"
        for where in ("source", "target"):
            assert {"return", "discounted_return", "length"} <= set(entry["measured"][where])


@pytest.fixture
def tiny_recipes(tmp_path, monkeypatch):
    folder = tmp_path / "package"
    (folder / "recipes").mkdir(parents=True)
    (folder / "recipes" / "ddpg-Pendulum.yaml").write_text(
        """
target: Pendulum-v1
ships:
  ddpg-Pendulum-weak: student_episode1
  ddpg-Pendulum-strong: student_episode3
train:
  env_id: Pendulum-v1
  total_steps: 5000
  max_episodes: 3
  snapshot_episodes: [1, 3]
  agent: {hidden_sizes: [16], batch_size: 32, warmup_steps: 100}
  advice: {method: none}
  eval_every: 400
  eval_episodes: 1
"""
    )
    monkeypatch.setattr(zoo, "ZOO_DIR", folder)
    return folder


def test_zoo_build_trains_snapshots_measures_and_writes_the_manifest(
    tmp_path, tiny_recipes, capsys
):
    into = tmp_path / "zoo"
    args = ["zoo", "build", "ddpg-Pendulum", "--into", str(into), "--runs", str(tmp_path / "r")]
    assert main([*args, "--quiet"]) == 0
    manifest = json.loads((into / "manifest.json").read_text())["advisors"]
    assert [e["file"] for e in manifest] == [
        "ddpg-Pendulum-strong.safetensors",
        "ddpg-Pendulum-weak.safetensors",
    ]
    weak = manifest[1]
    assert weak["training_episodes"] == 1 and weak["training_steps"] == 200  # Pendulum: 200 steps
    assert weak["train_seconds"] > 0 and weak["source_task"] == "Pendulum-v1"
    assert weak["measured"]["target"]["length"] == 200.0
    assert "x_distance" not in weak["measured"]["target"]
    assert load_actor(into / weak["file"]).metadata["extra"]["episodes"] == 1
    rows = (tmp_path / "r" / "ddpg-Pendulum" / "metrics.csv").read_text().splitlines()
    assert rows[-1].startswith("600,3,")  # stopped after 3 episodes, with a last evaluation
    # a second build finds the finished run and only ships and measures again
    assert main([*args, "--quiet"]) == 0
    again = json.loads((into / "manifest.json").read_text())["advisors"]
    assert [e["sha256"] for e in again] == [e["sha256"] for e in manifest]


def test_unknown_recipes_and_a_missing_folder_are_user_errors(tiny_recipes, capsys):
    assert main(["zoo", "build", "nothing", "--into", "x"]) == 2
    assert "no zoo recipe named 'nothing'; the recipes: ddpg-Pendulum" in capsys.readouterr().err
    assert main(["zoo", "build", "ddpg-Pendulum"]) == 2
    assert "--into" in capsys.readouterr().err


def test_zoo_list_prints_the_manifest(capsys):
    assert main(["zoo"]) == 0
    out = capsys.readouterr().out
    assert "advisors in" in out
    for entry in zoo.read_manifest():
        assert entry["file"].removesuffix(".safetensors") in out


def test_zoo_list_as_markdown(capsys):
    assert main(["zoo", "--markdown"]) == 0
    lines = capsys.readouterr().out.strip().splitlines()
    assert lines[0].startswith("| advisor | source task |")
    assert len(lines) == 2 + len(zoo.read_manifest())


def test_snapshots_by_steps_and_by_episodes(tmp_path):
    from advice_gym.algorithms import Trainer, load_config

    config = load_config(
        overrides={
            "env_id": "Pendulum-v1",
            "total_steps": 450,
            "eval_every": 450,
            "eval_episodes": 1,
            "out_dir": str(tmp_path),
            "progress": False,
            "tensorboard": False,
            "advice.method": "none",
            "agent.hidden_sizes": [8],
            "agent.batch_size": 16,
            "agent.warmup_steps": 100,
            "snapshot_steps": [150, 300],
            "snapshot_episodes": [2],
        }
    )
    Trainer(config).run()
    for name, steps, episodes in (("step150", 150, 0), ("step300", 300, 1), ("episode2", 400, 2)):
        meta = load_actor(tmp_path / f"student_{name}.safetensors").metadata
        assert meta["training_steps"] == steps and meta["extra"]["episodes"] == episodes
        assert meta["measured_return"] is None  # a snapshot between evaluations
