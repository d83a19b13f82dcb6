"""One learner update four ways: eager float32, ``torch.compile``, bfloat16 autocast, and
written by hand as a few large kernels.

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
* by hand: the same update with no autograd: forward and backward passes written as ``addmm``
  and ``mm`` products into buffers allocated once, ReLU and its backward in place, the
  gradients written straight into the parameters' ``.grad``, then the learner's own fused
  Adam and its one-call Polyak averaging. `handwritten_update` equals eager float32 to
  float rounding (tested).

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
from typing import cast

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


def _linears(net: torch.nn.Module) -> list[torch.nn.Linear]:
    return [m for m in net.modules() if isinstance(m, torch.nn.Linear)]


class _Pass:
    """An MLP's forward pass into buffers allocated once, keeping what its backward needs."""

    def __init__(self, layers: list[torch.nn.Linear], rows: int) -> None:
        self.layers = layers
        self.outputs = [torch.empty(rows, m.out_features) for m in layers]
        self.grads = [torch.empty(rows, m.in_features) for m in layers]

    def forward(self, x: torch.Tensor) -> torch.Tensor:
        """ReLU after every layer but the last; the last layer's output, raw."""
        self.inputs = [x]
        for i, (m, out) in enumerate(zip(self.layers, self.outputs, strict=True)):
            torch.addmm(m.bias, self.inputs[-1], m.weight.t(), out=out)
            if i < len(self.layers) - 1:
                out.relu_()
                self.inputs.append(out)
        return self.outputs[-1]

    def backward(self, grad: torch.Tensor, *, weights: bool) -> torch.Tensor:
        """From the gradient at the output: the gradient at the input, and with ``weights``
        the parameters' gradients written into their ``.grad``."""
        for i in range(len(self.layers) - 1, -1, -1):
            m, x = self.layers[i], self.inputs[i]
            if weights:
                assert m.weight.grad is not None and m.bias.grad is not None
                torch.mm(grad.t(), x, out=m.weight.grad)
                torch.sum(grad, dim=0, out=m.bias.grad)
            torch.mm(grad, m.weight, out=self.grads[i])
            grad = self.grads[i]
            if i > 0:
                grad.mul_(x > 0)  # ReLU's backward, in place
        return grad


def handwritten_update(agent: TD3, rows: int = 256) -> Callable[[Batch], object]:
    """DDPG's update of ``agent`` (one critic, the actor at every update, no clipping), as
    `TD3.update` computes it, without autograd."""
    config = agent.config
    if (config.n_critics, config.policy_delay, config.target_policy_noise) != (1, 1, 0.0):
        raise ValueError("the hand-written update is DDPG's: one critic, no delay, no smoothing")
    if config.max_grad_norm is not None:
        raise ValueError("the hand-written update does not clip gradients")
    actor, critic = _Pass(_linears(agent.actor), rows), _Pass(_linears(agent.critic), rows)
    actor_target = _Pass(_linears(agent.actor_target), rows)
    critic_target = _Pass(_linears(agent.critic_target), rows)
    for p in [*agent._params["actor"], *agent._params["critic"]]:
        p.grad = torch.zeros_like(p)
    obs_size = actor.layers[0].in_features
    joint = torch.empty(rows, obs_size + agent.act_size)  # [s, a] for the critic
    scale, shift = (
        cast(torch.Tensor, getattr(agent.actor, n)) for n in ("action_scale", "action_bias")
    )

    def act(net: _Pass, obs: torch.Tensor) -> torch.Tensor:
        """``mu(s)`` into ``joint``'s action columns; returns tanh's output."""
        squashed = net.forward(obs).tanh_()
        torch.addcmul(shift, squashed, scale, out=joint[:, obs_size:])
        return squashed

    @torch.no_grad()
    def update(batch: Batch) -> object:
        obs, actions = agent.tensor(batch.obs), agent.tensor(batch.actions)
        rewards, terminated = agent.tensor(batch.rewards), agent.tensor(batch.terminated)
        next_obs = agent.tensor(batch.next_obs)
        # the Bellman target, from the target networks
        joint[:, :obs_size] = next_obs
        act(actor_target, next_obs)
        next_value = critic_target.forward(joint)[:, 0]
        target = rewards + config.gamma * (1.0 - terminated) * next_value
        # the critic's regression on it
        joint[:, :obs_size], joint[:, obs_size:] = obs, actions
        error = critic.forward(joint)[:, 0] - target
        critic_loss = error.square().mean()
        critic.backward((error * (2.0 / rows))[:, None], weights=True)
        agent.critic_optimizer.step()
        # the actor ascends Q(s, mu(s)) of the updated critic
        squashed = act(actor, obs)
        policy_loss = -critic.forward(joint).mean()
        at_joint = critic.backward(torch.full((rows, 1), -1.0 / rows), weights=False)
        at_squashed = at_joint[:, obs_size:] * scale * (1.0 - squashed.square())
        actor.backward(at_squashed, weights=True)
        agent.actor_optimizer.step()
        agent.updates += 1
        agent._polyak("actor")
        agent._polyak("critic")
        return float(critic_loss), float(policy_loss)

    return update


def configurations() -> dict[str, Callable[[Batch], object]]:
    """Name -> one update on a batch (each with its own agent, the same initial weights)."""
    space = gym.spaces.Box(-1.0, 1.0, (3,))

    def agent() -> TD3:
        torch.manual_seed(0)
        return TD3(11, space, AgentConfig())

    eager, compiled, bf16, by_hand = agent(), agent(), agent(), agent()
    compiled_update = compiled_losses(compiled)

    def bf16_update(batch: Batch) -> object:
        with torch.autocast("cpu", dtype=torch.bfloat16):
            return bf16.update(batch)

    return {
        "eager float32": eager.update,
        "torch.compile (Inductor)": compiled_update,
        "bfloat16 autocast": bf16_update,
        "by hand (addmm/mm into buffers, no autograd)": handwritten_update(by_hand),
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
