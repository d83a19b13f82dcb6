"""One learner update three ways: eager float32, ``torch.compile``, and bfloat16 autocast.

The DDPG update of `advice_gym.algorithms.TD3` (256x256 actor and critic, batch 256, one
torch thread) on batches of a filled replay buffer, timed for ``--updates`` updates per
round, configurations round-robin for ``--rounds`` rounds, median reported, with the ratio to
eager float32 of the same run.

* ``torch.compile``: the same update with its two losses (the critic's regression on the
  Bellman target, the actor's ``-Q(s, mu(s))``) compiled by the default Inductor backend, their
  backward passes included; the optimiser steps and Polyak averaging as in eager (Adam is
  already one fused kernel). Compiling ``TD3.update`` whole recompiles at every call (its
  update counter is a Python int). On the CPU Inductor needs a C++ compiler (gcc); the
  compilation is done before timing.
* bfloat16: the update under ``torch.autocast("cpu", torch.bfloat16)``: products in bf16
  (AMX or AVX-512-BF16 where the CPU has them), weights and optimiser state in float32.

Usage: ``python benchmarks/update_variants.py [--updates 200] [--rounds 5]``
"""

from __future__ import annotations

import os

for _var in ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ.setdefault(_var, "1")

import argparse
import statistics
import time
import warnings
from collections.abc import Callable

import gymnasium as gym
import numpy as np
import torch

from adapters.sweeps.machine import describe_machine
from advice_gym.algorithms import TD3, AgentConfig
from advice_gym.algorithms.common.buffer import Batch, ReplayBuffer
from advice_gym.files import user_cache_dir

torch.set_num_threads(1)
# Inductor's compiled kernels go to the user's cache folder, not to the shared temp folder
os.environ.setdefault("TORCHINDUCTOR_CACHE_DIR", str(user_cache_dir("torchinductor")))


def filled_buffer(rng: np.random.Generator, size: int = 10_000) -> ReplayBuffer:
    """A buffer of Hopper-shaped random transitions."""
    buffer = ReplayBuffer(size, 11, 3)
    for _ in range(size):
        obs, next_obs = rng.normal(size=(2, 11)).astype(np.float32)
        buffer.add(obs, rng.uniform(-1, 1, 3).astype(np.float32), 1.0, next_obs, False)
    return buffer


def compiled_losses(agent: TD3) -> Callable[[Batch], object]:
    """DDPG's update (as `TD3.update` with one critic) with both losses compiled."""
    gamma = agent.config.gamma

    def critic_loss(
        obs: torch.Tensor,
        actions: torch.Tensor,
        rewards: torch.Tensor,
        terminated: torch.Tensor,
        next_obs: torch.Tensor,
    ) -> torch.Tensor:
        with torch.no_grad():
            next_value = agent.critic_target(next_obs, agent.actor_target(next_obs)).min(dim=0)
            target = rewards + gamma * (1.0 - terminated) * next_value.values
        return ((agent.critic(obs, actions) - target[None]) ** 2).mean(dim=1).sum()

    def actor_loss(obs: torch.Tensor) -> torch.Tensor:
        return -agent.critic(obs, agent.actor(obs))[0].mean()

    critic_loss_c, actor_loss_c = torch.compile(critic_loss), torch.compile(actor_loss)

    def update(batch: Batch) -> object:
        fields = (batch.obs, batch.actions, batch.rewards, batch.terminated, batch.next_obs)
        obs, actions, rewards, terminated, next_obs = map(agent.tensor, fields)
        loss = critic_loss_c(obs, actions, rewards, terminated, next_obs)
        agent.critic_optimizer.zero_grad(set_to_none=True)
        loss.backward()
        agent.critic_optimizer.step()
        agent._critic_requires_grad(False)
        policy_loss = actor_loss_c(obs)
        agent.actor_optimizer.zero_grad(set_to_none=True)
        policy_loss.backward()
        agent._critic_requires_grad(True)
        agent.actor_optimizer.step()
        agent._polyak("actor")
        agent._polyak("critic")
        return float(loss), float(policy_loss)

    return update


def configurations() -> dict[str, Callable[[Batch], object]]:
    """Name -> one update on a batch (each with its own agent, the same initial weights)."""
    space = gym.spaces.Box(-1.0, 1.0, (3,))

    def agent() -> TD3:
        torch.manual_seed(0)
        return TD3(11, space, AgentConfig())

    eager, compiled, bf16 = agent(), agent(), agent()
    compiled_update = compiled_losses(compiled)

    def bf16_update(batch: Batch) -> object:
        with torch.autocast("cpu", dtype=torch.bfloat16):
            return bf16.update(batch)

    return {
        "eager float32": eager.update,
        "torch.compile (Inductor)": compiled_update,
        "bfloat16 autocast": bf16_update,
    }


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--updates", type=int, default=200)
    parser.add_argument("--rounds", type=int, default=5)
    args = parser.parse_args()
    rng = np.random.default_rng(0)
    buffer = filled_buffer(rng)
    batches = [buffer.sample(256, rng) for _ in range(args.updates)]
    configs = configurations()
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")  # Inductor's notes while it compiles
        start = time.perf_counter()
        configs["torch.compile (Inductor)"](batches[0])  # compile before timing
        compile_s = time.perf_counter() - start
        times: dict[str, list[float]] = {name: [] for name in configs}
        for _ in range(args.rounds):
            for name, update in configs.items():
                start = time.perf_counter()
                for batch in batches:
                    update(batch)
                times[name].append((time.perf_counter() - start) / len(batches))
    medians = {name: statistics.median(t) for name, t in times.items()}
    print(
        f"machine: {describe_machine()}, torch {torch.__version__}, "
        f"1 thread; {args.updates} updates x {args.rounds} rounds; compiling took {compile_s:.0f} s"
    )
    print("\n| DDPG update | ms/update | vs eager float32 |\n|---|---|---|")
    eager = medians["eager float32"]
    for name, seconds in medians.items():
        print(f"| {name} | {seconds * 1e3:.2f} | {seconds / eager:.2f} |")


if __name__ == "__main__":
    main()
