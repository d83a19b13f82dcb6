"""Shared fixtures: real Hopper-v5 environments and small advisors."""

from __future__ import annotations

import itertools
import os

os.environ.setdefault("MUJOCO_GL", "egl")  # never open a window in tests

import gymnasium as gym
import numpy as np
import pytest

from advice_gym import CallableAdvisor, MLPAdvisor

HOPPER_OBS = 11
HOPPER_ACT = 3


def make_mlp(
    name: str,
    sizes: tuple[int, ...] = (HOPPER_OBS, 32, 32, HOPPER_ACT),
    seed: int = 0,
    **kwargs: object,
) -> MLPAdvisor:
    """A random-weight MLP advisor with the given layer sizes."""
    rng = np.random.default_rng(seed)
    weights = [rng.normal(0, 1 / np.sqrt(a), (a, b)) for a, b in itertools.pairwise(sizes)]
    biases = [rng.normal(0, 0.1, b) for b in sizes[1:]]
    return MLPAdvisor(weights, biases, name=name, **kwargs)  # type: ignore[arg-type]


def constant(name: str, value: float, dim: int = HOPPER_ACT) -> CallableAdvisor:
    """An advisor that always proposes ``value`` in every dimension."""
    return CallableAdvisor(lambda obs: np.full((len(obs), dim), value), name=name)


@pytest.fixture
def hopper() -> gym.Env:
    env = gym.make("Hopper-v5")
    yield env
    env.close()


def quick_train_args(out: object, steps: int = 200, warmup: int = 100, hidden: str = "[16]"):
    """``advice-gym train`` flags for a short run: few steps, one evaluation, a tiny network."""
    return [
        "--steps",
        str(steps),
        "--set",
        f"eval_every={steps}",
        "--set",
        "eval_episodes=1",
        "--set",
        f"agent.warmup_steps={warmup}",
        "--set",
        "agent.batch_size=32",
        "--set",
        f"agent.hidden_sizes={hidden}",
        "--set",
        "tensorboard=false",
        "--out",
        str(out),
        "--quiet",
    ]


def swing_up(obs: np.ndarray) -> np.ndarray:
    """A Pendulum-v1 controller: energy pumping, then PD near the top (about -130).

    Pendulum's dynamics are ``theta'' = 15 sin(theta) + 3 u``; the energy is 15 at the top.
    """
    cos, velocity = obs[:, 0], obs[:, 2]
    energy = 0.5 * velocity**2 + 15.0 * cos
    pump = np.clip(0.5 * (15.0 - energy) * np.sign(velocity + 1e-6), -2.0, 2.0)
    balance = np.clip(-10.0 * np.arctan2(obs[:, 1], cos) - 2.0 * velocity, -2.0, 2.0)
    return np.where(cos > 0.85, balance, pump)[:, None]


def pendulum_config(out_dir, method: str = "none", steps: int = 5000, **overrides):
    """A short Pendulum-v1 run of ``method`` (64x64 networks, 500 warm-up steps, evaluated
    at its end), with dotted ``overrides`` on top."""
    from advice_gym.algorithms import load_config

    settings = {
        "env_id": "Pendulum-v1",
        "total_steps": steps,
        "seed": 0,
        "eval_every": steps,
        "eval_episodes": 5,
        "checkpoint_every": 1000,
        "out_dir": str(out_dir),
        "progress": False,
        "tensorboard": False,
        "advice.method": method,
        "agent.hidden_sizes": [64, 64],
        "agent.batch_size": 64,
        "agent.warmup_steps": 500,
        "agent.actor_lr": 1e-3,
        "agent.critic_lr": 1e-3,
    }
    settings.update(overrides)
    return load_config(overrides=settings)


def trained_hopper_run(out_dir, steps: int = 400, **overrides):
    """A finished short Hopper-v5 run of LEA-V with the zoo's strong advisor (TD3, one hidden
    layer of 16, 200 warm-up steps, evaluated and checkpointed at its end), with dotted
    ``overrides`` on top: its `Trainer`, for the scripts that read a run's folder."""
    from adapters.runs import library_for_config
    from advice_gym.algorithms import Trainer, load_config

    settings = {
        "env_id": "Hopper-v5",
        "total_steps": steps,
        "eval_every": steps,
        "eval_episodes": 1,
        "checkpoint_every": steps,
        "progress": False,
        "tensorboard": False,
        "agent.algorithm": "td3",
        "agent.hidden_sizes": [16],
        "agent.warmup_steps": 200,
        "advice.method": "lea-v",
        "advice.advisors": [{"format": "zoo", "path": "ddpg-Hopper-strong"}],
        "out_dir": str(out_dir),
    }
    settings.update(overrides)
    config = load_config(overrides=settings)
    trainer = Trainer(config, library_for_config(config))
    trainer.run()
    return trainer


def script_module(path):
    """The module of a script beside the packages (``experiments/``, ``benchmarks/``), loaded
    from its file and registered in ``sys.modules`` (dataclasses look their module up there)."""
    import importlib.util
    import sys

    name = f"script_{path.parent.name}_{path.stem}"
    module_spec = importlib.util.spec_from_file_location(name, path)
    module = importlib.util.module_from_spec(module_spec)
    sys.modules[name] = module
    module_spec.loader.exec_module(module)
    return module


def experiment_script(name: str):
    """The module of ``experiments/<name>.py``, loaded from its file."""
    from pathlib import Path

    return script_module(Path(__file__).resolve().parent.parent / "experiments" / f"{name}.py")
