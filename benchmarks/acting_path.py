"""The acting path, and whole runs in the authors' regime against Stable-Baselines3.

In the authors' regime (1,000 updates after every 10,000 environment steps) a run is bound by
what happens at every step: the physics, the student's action, the advice, LEA's eq. 5
selection and the replay buffer. Part 1 times those per step on Hopper-v5, side by side in
round-robin rounds (medians); part 2 times whole runs of 20,000 steps: our DDPG and LEA-V
with the authors' preset, and SB3's DDPG with ``train_freq=10000, gradient_steps=1000`` (the
same update schedule), one torch thread each.

Usage: ``python benchmarks/acting_path.py [--steps 5000] [--rounds 5] [--run-steps 20000]``
"""

from __future__ import annotations

import os

for _var in ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ.setdefault(_var, "1")

import argparse
import statistics
import tempfile
import time
import warnings
from collections.abc import Callable, Sequence

import gymnasium as gym
import numpy as np
import torch
from guided_env_overhead import time_steps

from adapters.sweeps.machine import describe_machine
from advice_gym import GuidedEnv
from advice_gym.algorithms import TD3, AgentConfig, Trainer, load_config
from advice_gym.algorithms.common.buffer import ReplayBuffer
from advice_gym.algorithms.lea import select_advice
from advice_gym.algorithms.methods import method_named
from advice_gym.zoo import load_zoo

torch.set_num_threads(1)


def per_step(steps: int) -> dict[str, Callable[[], float]]:
    """Configurations: each returns the seconds of ``steps`` steps.

    Every configuration executes the same pre-drawn actions (so the same episodes, resets
    included) and does its acting work beside them: what each row adds is that work alone.
    """
    space = gym.spaces.Box(-1.0, 1.0, (3,))  # Hopper's actions
    torch_agent = TD3(11, space, AgentConfig())
    numpy_agent = TD3(11, space, AgentConfig(acting="numpy"))
    numpy_agent.load_state_dict(torch_agent.state_dict())
    rng = np.random.default_rng(0)
    actions = rng.uniform(-1, 1, (steps, 3)).astype(np.float32)
    advisors = load_zoo("td3-Hopper*")
    buffer = ReplayBuffer(steps, 11, 3, num_advisors=len(advisors) + 1, store_next_advice=True)

    def loop(env: gym.Env, work: Callable[[np.ndarray, dict], object]) -> float:
        buffer.position = buffer.size = 0
        obs, info = env.reset(seed=0)
        start = time.perf_counter()
        for action in actions:
            work(obs, info)
            obs, _, terminated, truncated, info = env.step(action)
            if terminated or truncated:
                obs, info = env.reset()
        return time.perf_counter() - start

    def student(agent: TD3) -> Callable[[np.ndarray, dict], object]:
        return lambda obs, _: agent.act(obs, rng)

    def lea(agent: TD3, store: bool) -> Callable[[np.ndarray, dict], object]:
        """Eq. 5 over the advice on offer and the student's action, as at a free step (and
        the transition stored, with ``store``)."""

        def work(obs: np.ndarray, info: dict) -> np.ndarray:
            mu = agent.policy_mean(obs, "target")
            select_advice(agent, obs, info["advice"], info["advice_valid"], mu, "target")
            action = agent.act(obs, rng)
            if store:
                advice = (info["advice"], info["advice_valid"])
                buffer.add(obs, action, 0.0, obs, False, next_advice=advice)
            return action

        return work

    def guided() -> gym.Env:
        return GuidedEnv(gym.make("Hopper-v5"), advisors, commitment=5)

    def hopper() -> gym.Env:
        return gym.make("Hopper-v5")

    return {
        "bare Hopper-v5 step": lambda: time_steps(hopper(), actions),
        "+ the student's action (256x256 actor, noise)": lambda: loop(
            hopper(), student(torch_agent)
        ),
        "+ advice of 3 MLPs and random (GuidedEnv)": lambda: loop(guided(), lambda o, i: None),
        "+ advice, eq. 5 and the student's action (LEA)": lambda: loop(
            guided(), lea(torch_agent, store=False)
        ),
        "+ advice, eq. 5, action and the replay buffer": lambda: loop(
            guided(), lea(torch_agent, store=True)
        ),
        "+ the student's action, numpy acting": lambda: loop(hopper(), student(numpy_agent)),
        "+ advice, eq. 5 and action, numpy acting": lambda: loop(
            guided(), lea(numpy_agent, store=False)
        ),
        "+ advice, eq. 5, action and buffer, numpy acting": lambda: loop(
            guided(), lea(numpy_agent, store=True)
        ),
    }


def whole_runs(steps: int) -> dict[str, Callable[[], float]]:
    def ours(method: str, acting: str = "torch") -> Callable[[], float]:
        def run() -> float:
            with tempfile.TemporaryDirectory() as out:
                config = load_config(
                    overrides={
                        "env_id": "Hopper-v5",
                        "preset": "authors",
                        "advice.method": method,
                        "total_steps": steps,
                        "eval_every": 10 * steps,
                        "eval_episodes": 1,
                        "out_dir": out,
                        "progress": False,
                        "tensorboard": False,
                        "checkpoint_every": 10 * steps,
                        "agent.acting": acting,
                    }
                )
                advisors = load_zoo("td3-Hopper*") if method_named(method).uses_advisors else []
                start = time.perf_counter()
                Trainer(config, advisors).run()
                return time.perf_counter() - start

        return run

    def sb3_ddpg() -> float:
        import stable_baselines3 as sb3
        from stable_baselines3.common.noise import NormalActionNoise

        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            model = sb3.TD3(
                "MlpPolicy",
                gym.make("Hopper-v5"),
                learning_rate=1e-3,
                learning_starts=1000,
                train_freq=10_000,
                gradient_steps=1000,
                action_noise=NormalActionNoise(np.zeros(3), 0.2 * np.ones(3)),
                policy_delay=1,
                target_policy_noise=0.0,
                policy_kwargs={"net_arch": [256, 256], "n_critics": 1},
                device="cpu",
                seed=0,
            )
            start = time.perf_counter()
            model.learn(steps)
            return time.perf_counter() - start

    return {
        "advice-gym DDPG, authors preset": ours("none"),
        "advice-gym LEA-V (3 advisors), authors preset": ours("lea-v"),
        "advice-gym DDPG, authors preset, numpy acting": ours("none", "numpy"),
        "advice-gym LEA-V (3 advisors), authors preset, numpy acting": ours("lea-v", "numpy"),
        "SB3 DDPG, train_freq=10000, gradient_steps=1000": sb3_ddpg,
    }


def rounds(configs: dict[str, Callable[[], float]], n: int) -> dict[str, float]:
    times: dict[str, list[float]] = {name: [] for name in configs}
    for _ in range(n):
        for name, run in configs.items():
            times[name].append(run())
    return {name: statistics.median(t) for name, t in times.items()}


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--steps", type=int, default=5000)
    parser.add_argument("--rounds", type=int, default=5)
    parser.add_argument("--run-steps", type=int, default=20_000, help="0: no whole runs")
    parser.add_argument("--run-rounds", type=int, default=1)
    args = parser.parse_args()
    print(f"{describe_machine()}, 1 thread")
    medians = rounds(per_step(args.steps), args.rounds)
    bare = medians["bare Hopper-v5 step"]
    rows = [(n, f"{t / args.steps * 1e6:.1f}", f"{t / bare:.2f}") for n, t in medians.items()]
    table(f"per step ({args.steps} steps, median of {args.rounds})", ["us/step", "x bare"], rows)
    if args.run_steps == 0:
        return
    runs = rounds(whole_runs(args.run_steps), args.run_rounds)
    sb3 = runs["SB3 DDPG, train_freq=10000, gradient_steps=1000"]
    rows2 = [
        (n, f"{t:.1f}", f"{args.run_steps / t:.0f}", f"{sb3 / t:.2f}") for n, t in runs.items()
    ]
    table(f"whole run, {args.run_steps} steps", ["seconds", "steps/s", "x SB3 speed"], rows2)


def table(title: str, columns: list[str], rows: Sequence[tuple[str, ...]]) -> None:
    print(f"\n| {title} | " + " | ".join(columns) + " |")
    print("|---" * (len(columns) + 1) + "|")
    for row in rows:
        print("| " + " | ".join(row) + " |")


if __name__ == "__main__":
    main()
