"""Per-step cost of GuidedEnv against the bare environment, side by side in one run.

Every configuration steps Hopper-v5 with the same pre-drawn actions (resets included).
The configurations are run round-robin for several rounds and the median per configuration
is reported, so that drifts of the machine hit all of them alike. Ratios are to the bare env
of the same run.

Usage: ``python benchmarks/guided_env_overhead.py [--steps 20000] [--rounds 5]``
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
from collections.abc import Callable
from typing import cast

import gymnasium as gym
import numpy as np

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


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--steps", type=int, default=20_000)
    parser.add_argument("--rounds", type=int, default=5)
    args = parser.parse_args()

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
        f"machine: {platform.processor() or platform.machine()}, {os.cpu_count()} cores, "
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
