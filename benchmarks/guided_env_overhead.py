"""Per-step cost of GuidedEnv against the bare environment, side by side in one run.

Every configuration steps Hopper-v5 with the same pre-drawn actions (resets included).
The configurations are run round-robin for several rounds and the median per configuration
is reported, so that drifts of the machine hit all of them alike. Ratios are to the bare env
of the same run.

``--breakdown`` prints, instead, where the advice's cost goes: the 3 MLPs' stacked product
with its weights in cache and after a pass over 8 MB of other memory (as a physics step
leaves the cache), the advisor library's call around it, and the random advisor alone.

Usage: ``python benchmarks/guided_env_overhead.py [--steps 20000] [--rounds 5] [--breakdown]``
"""

from __future__ import annotations

import os

for _var in ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ.setdefault(_var, "1")

import argparse
import itertools
import platform
import statistics
import tempfile
import time
import warnings
from collections.abc import Callable
from typing import cast

import gymnasium as gym
import numpy as np

from adapters.sweeps.machine import describe_machine
from advice_gym import GuidedEnv, MLPAdvisor

HIDDEN = (256, 256)


def mlp_advisor(name: str, seed: int, obs_size: int = 11, act_size: int = 3) -> MLPAdvisor:
    """A TD3-shaped actor (256x256, ReLU, tanh output) with random weights."""
    rng = np.random.default_rng(seed)
    sizes = (obs_size, *HIDDEN, act_size)
    weights = [rng.normal(0, 1 / np.sqrt(a), (a, b)) for a, b in itertools.pairwise(sizes)]
    biases = [np.zeros(b) for b in sizes[1:]]
    return MLPAdvisor(weights, biases, name=name)


def torch_advisors(count: int) -> list | None:
    """The same networks as torch modules behind TorchModuleAdvisor (None without torch)."""
    try:
        import torch
    except ImportError:
        return None
    from advice_gym import TorchModuleAdvisor

    torch.set_num_threads(1)
    out = []
    for k in range(count):
        numpy_version = mlp_advisor(f"t{k}", seed=k)
        layers: list[torch.nn.Module] = []
        for i, (w, b) in enumerate(zip(numpy_version.weights, numpy_version.biases, strict=True)):
            linear = torch.nn.Linear(*w.shape)
            linear.weight.data = torch.from_numpy(w.T.copy())
            linear.bias.data = torch.from_numpy(b.copy())
            last = i == len(numpy_version.weights) - 1
            layers += [linear, torch.nn.Tanh() if last else torch.nn.ReLU()]
        out.append(TorchModuleAdvisor(torch.nn.Sequential(*layers), name=f"t{k}"))
    return out


def onnx_advisors(count: int, folder: str) -> list | None:
    """The same networks exported to ONNX and run by ONNX Runtime (None without it)."""
    modules = torch_advisors(count)
    try:
        import onnxruntime  # noqa: F401
        import torch

        from adapters.formats.onnx import OnnxAdvisor
    except ImportError:
        return None
    if modules is None:
        return None
    env = gym.make("Hopper-v5")
    out = []
    for k, advisor in enumerate(modules):
        path = os.path.join(folder, f"advisor{k}.onnx")
        with warnings.catch_warnings():  # the TorchScript exporter, deprecated since torch 2.9
            warnings.filterwarnings("ignore", "You are using the legacy", DeprecationWarning)
            warnings.filterwarnings("ignore", "The feature will be removed", DeprecationWarning)
            torch.onnx.export(
                advisor._module,
                (torch.zeros(1, 11),),
                path,
                input_names=["input"],
                dynamic_axes={"input": {0: "batch"}},
                opset_version=17,
                dynamo=False,
            )
        out.append(
            OnnxAdvisor(
                path,
                observation_space=cast(gym.spaces.Box, env.observation_space),
                action_space=cast(gym.spaces.Box, env.action_space),
                name=f"o{k}",
            )
        )
    return out


def configurations(folder: str) -> dict[str, Callable[[], gym.Env]]:
    """Name -> factory of the env to time."""
    configs: dict[str, Callable[[], gym.Env]] = {"bare Hopper-v5": lambda: gym.make("Hopper-v5")}

    def numpy_mlps(k: int) -> Callable[[], gym.Env]:
        return lambda: GuidedEnv(
            gym.make("Hopper-v5"),
            [mlp_advisor(f"m{i}", seed=i) for i in range(k)],
            random_advisor=False,
        )

    for k in (1, 3, 8):
        configs[f"GuidedEnv, {k} MLP (numpy)"] = numpy_mlps(k)
    configs["GuidedEnv, 3 MLP + random"] = lambda: GuidedEnv(
        gym.make("Hopper-v5"), [mlp_advisor(f"m{i}", seed=i) for i in range(3)]
    )
    if torch_advisors(1) is not None:
        configs["GuidedEnv, 3 MLP (torch)"] = lambda: GuidedEnv(
            gym.make("Hopper-v5"), torch_advisors(3) or [], random_advisor=False
        )
    onnx = onnx_advisors(3, folder)
    if onnx is not None:
        configs["GuidedEnv, 3 MLP (ONNX Runtime)"] = lambda: GuidedEnv(
            gym.make("Hopper-v5"), onnx, random_advisor=False
        )
    return configs


def time_steps(env: gym.Env, actions: np.ndarray) -> float:
    """Seconds to take ``len(actions)`` steps, resetting when an episode ends."""
    env.reset(seed=0)
    start = time.perf_counter()
    for action in actions:
        _, _, terminated, truncated, _ = env.step(action)
        if terminated or truncated:
            env.reset()
    return time.perf_counter() - start


def breakdown(calls: int = 3000) -> None:
    """Microseconds per call of the parts of the advice, hot and with a cold cache."""
    from advice_gym.advisors.library import AdvisorLibrary
    from advice_gym.advisors.mlp import MLPStack
    from advice_gym.advisors.random import RandomAdvisor

    def per_call(work: Callable[[], object], n: int = calls) -> float:
        for _ in range(100):
            work()
        start = time.perf_counter()
        for _ in range(n):
            work()
        return 1e6 * (time.perf_counter() - start) / n

    env = gym.make("Hopper-v5")
    mlps = [mlp_advisor(f"m{i}", seed=i) for i in range(3)]
    space = cast(gym.spaces.Box, env.action_space)
    stack, library = MLPStack(mlps), AdvisorLibrary(mlps, space)
    obs = np.random.default_rng(0).normal(size=(1, 11)).astype(np.float32)
    other = np.random.default_rng(1).random(2_000_000).astype(np.float32)  # 8 MB

    def after_eviction(work: Callable[[], object], n: int = calls // 10) -> float:
        total = 0.0
        for _ in range(n):
            other.sum()
            start = time.perf_counter()
            work()
            total += time.perf_counter() - start
        return 1e6 * total / n

    random_advisor = RandomAdvisor(space, seed=0)
    with_random = AdvisorLibrary([*mlps, RandomAdvisor(space, seed=0)], space)
    rows = {
        "3 MLPs' stacked product, weights in cache": per_call(lambda: stack(obs)),
        "the same after 8 MB of other reads": after_eviction(lambda: stack(obs)),
        "advisor library of the 3 MLPs, in cache": per_call(lambda: library(obs)),
        "the same after 8 MB of other reads ": after_eviction(lambda: library(obs)),
        "library of the 3 MLPs and random, in cache": per_call(lambda: with_random(obs)),
        "the random advisor alone": per_call(lambda: random_advisor(obs)),
    }
    print(f"| {'part of the advice (one observation)':<44} | {'us/call':>7} |")
    print(f"|{'-' * 46}|{'-' * 9}|")
    for name, micros in rows.items():
        print(f"| {name:<44} | {micros:>7.1f} |")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--steps", type=int, default=20_000)
    parser.add_argument("--rounds", type=int, default=5)
    parser.add_argument("--breakdown", action="store_true", help="where the advice's cost goes")
    args = parser.parse_args()
    if args.breakdown:
        breakdown()
        return

    actions = np.random.default_rng(0).uniform(-1, 1, (args.steps, 3)).astype(np.float32)
    configs = configurations(tempfile.mkdtemp())
    envs = {name: make() for name, make in configs.items()}
    for env in envs.values():  # warm-up: caches, lazy imports
        time_steps(env, actions[:500])
    samples: dict[str, list[float]] = {name: [] for name in envs}
    for _ in range(args.rounds):
        for name, env in envs.items():
            samples[name].append(time_steps(env, actions))
    median = {name: statistics.median(s) for name, s in samples.items()}
    bare = median["bare Hopper-v5"]

    print(
        f"machine: {describe_machine()}, "
        f"python {platform.python_version()}, numpy {np.__version__}, one BLAS thread"
    )
    print(f"{args.steps} steps x {args.rounds} rounds, median per configuration\n")
    print(f"| {'configuration':<32} | {'steps/s':>8} | {'us/step':>8} | {'ratio to bare':>13} |")
    print(f"|{'-' * 34}|{'-' * 10}|{'-' * 10}|{'-' * 15}|")
    for name, seconds in median.items():
        print(
            f"| {name:<32} | {args.steps / seconds:>8.0f} | {1e6 * seconds / args.steps:>8.1f} "
            f"| {seconds / bare:>13.2f} |"
        )
    for env in envs.values():
        env.close()


if __name__ == "__main__":
    main()
