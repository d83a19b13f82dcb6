"""Several seeds of one run trained in one process, their learners stacked (`StackedTD3`).

Each seed is a `Trainer` of its own, with its env (a `GuidedEnv` for the methods that take
advice), evaluation env, replay buffer, random generators, run folder, metrics and done
record, exactly as a separate run would have them. They train in the one training loop of
`advice_gym.algorithms.trainer.train_in_lockstep`, the loop of a single run too: one env step
each, then one update. The stack replaces the per-seed update by one stacked update of the
method's learner, and for methods that act without advice the per-seed actor forward pass by
a batched one. A method whose acting rule reads the critic (LEA-V, LEA-P, IBRL) or the advice
(RPL's and A2T's composed policies), or whose learner has state of its own (JSRL's
curriculum), acts with each seed's own learner, whose networks are views of the seed's part
of the stack.

Checkpoints are each seed's own, in the single-run format, written at the seed's episode
ends (a single run's state is reproducible only between episodes). Seeds end episodes at
different steps, so a stack that was stopped cannot continue in lockstep: it continues each
seed alone, as a `Trainer` would, from its last checkpoint.
"""

from __future__ import annotations

import ctypes
import sys
from collections.abc import Callable, Sequence
from pathlib import Path
from typing import Any, cast

import gymnasium as gym
import numpy as np
import torch

from advice_gym.advisors.base import Advisor
from advice_gym.algorithms.common.config import TrainConfig
from advice_gym.algorithms.common.logging import MetricsLogger
from advice_gym.algorithms.methods import Method, student_act
from advice_gym.algorithms.stacked import StackedTD3
from advice_gym.algorithms.trainer import (
    Trainer,
    TrainResult,
    Updates,
    run_defining,
    train_in_lockstep,
)

__all__ = ["StackedTrainer", "retain_freed_memory", "stackable"]


def stackable(config: TrainConfig) -> str | None:
    """Why runs of ``config`` cannot be stacked, or ``None`` when they can.

    Every method stacks; what cannot is a run that ends after a number of episodes.

    Examples:
        >>> from advice_gym.algorithms import load_config
        >>> stackable(load_config(overrides={"advice.method": "rpl"})) is None
        True
        >>> stackable(load_config(overrides={"max_episodes": 50}))
        'max_episodes ends seeds at different steps; stacked seeds run in lockstep'
    """
    if config.max_episodes is not None:
        return "max_episodes ends seeds at different steps; stacked seeds run in lockstep"
    return None


def _acts_without_advice(method: Method) -> bool:
    """The method acts with the student's noisy action alone: the stack computes it."""
    return method.act is student_act and not method.guided


class _Seed(Trainer):
    """One seed of a stack: a `Trainer` whose acting and updates the stack computes."""

    stack: StackedTD3 | None = None
    index = 0
    mean_action: np.ndarray | None = None
    generator: torch.Generator | None = None
    _synced_at = -1

    _weights_at = -1

    def _policy_action(self, obs: np.ndarray, info: dict[str, Any]) -> np.ndarray:
        if self.stack is None or self.mean_action is None:
            return super()._policy_action(obs, info)
        return self.agent.explore(self.mean_action, self.rng)

    def sync_counters(self) -> None:
        """The stack's update count and this seed's target members, into ``self.agent``
        (whose networks are views of the stack: `StackedTD3.share_weights`)."""
        if self.stack is not None and self._weights_at != self.stack.updates:
            self.stack.copy_counters_into(self.index, self.agent)
            self._weights_at = self.stack.updates

    def sync(self) -> None:
        """This seed's optimiser states and counters, into ``self.agent``."""
        if self.stack is not None and self._synced_at != self.stack.updates:
            self.stack.copy_into(self.index, self.agent)
            self._synced_at = self._weights_at = self.stack.updates

    def _evaluate(self, logger: MetricsLogger, metrics: dict[str, float], rate: float) -> None:
        self.sync()
        super()._evaluate(logger, metrics, rate)

    def _save_student(self, path: Path, *, measured: bool = True) -> Path | None:
        self.sync()
        return super()._save_student(path, measured=measured)

    def _state(self, *, with_buffer: bool = True) -> dict[str, Any]:
        self.sync()
        state = super()._state(with_buffer=with_buffer)
        if self.stack is not None and self.generator is not None:
            state["torch_rng"] = self.generator.get_state()  # this seed's stream, not torch's
            state["agent"] = _cloned(state["agent"])  # its own tensors, not the stack's views
        return state

    def _restore(self, state: dict[str, Any]) -> None:
        super()._restore(state)
        self.generator = _torch_stream()  # the restored stream, as a single run would go on


class _StackUpdates(Updates):
    """The seeds act and learn through one `StackedTD3`."""

    def __init__(self, stack: StackedTD3, batched_acting: bool) -> None:
        self.stack, self.batched_acting = stack, batched_acting

    def before_acting(self, seeds: Sequence[Trainer], observations: Sequence[Any]) -> None:
        """The students' mean actions in one call, or each seed's networks written into its
        own learner for its acting rule."""
        lead = cast(_Seed, seeds[0])
        if self.batched_acting:
            if lead.step >= lead.config.agent.warmup_steps:
                means = self.stack.mean_actions(np.stack([obs for obs, _ in observations]))
                for seed, mean in zip(seeds, means, strict=True):
                    cast(_Seed, seed).mean_action = mean
        else:  # its acting rule reads its learner, whose networks are views of the stack
            for seed in seeds:
                cast(_Seed, seed).sync_counters()

    def update(self, seeds: Sequence[Trainer]) -> None:
        """One stacked update."""
        size = seeds[0].config.agent.batch_size
        batches = [s.buffer.sample(size, s.rng) for s in seeds]
        for seed, metrics in zip(seeds, self.stack.update(batches), strict=True):
            seed.metrics = metrics


class StackedTrainer:
    """Train the runs of ``configs`` (one configuration, several seeds) in one process.

    Args:
        configs: the runs; they may differ only in ``seed`` and ``out_dir`` (and in
            ``progress``/``tensorboard``).
        advisors: the advisor library (``finetune`` starts the actors from one).
        env_factory: builds each seed's envs (default: `make_env`).

    Raises:
        ValueError: if the runs differ in anything else, or their method cannot be stacked
            (see `stackable`).

    Examples:
        >>> import tempfile
        >>> from advice_gym.algorithms import load_config
        >>> configs = [
        ...     load_config(overrides={
        ...         "env_id": "Pendulum-v1", "advice.method": "none", "seed": seed,
        ...         "total_steps": 400,
        ...         "eval_every": 200, "eval_episodes": 1, "progress": False,
        ...         "agent.warmup_steps": 200, "agent.batch_size": 32,
        ...         "agent.hidden_sizes": [16], "out_dir": tempfile.mkdtemp()})
        ...     for seed in (0, 1)
        ... ]
        >>> results = StackedTrainer(configs).run()
        >>> [r.steps for r in results]
        [400, 400]
    """

    def __init__(
        self,
        configs: Sequence[TrainConfig],
        advisors: Sequence[Advisor] = (),
        env_factory: Callable[[], gym.Env[Any, Any]] | None = None,
    ) -> None:
        if not configs:
            raise ValueError("a stack needs at least one run")
        reason = stackable(configs[0])
        if reason is not None:
            raise ValueError(reason)
        shared = [_shared_part(c) for c in configs]
        if any(part != shared[0] for part in shared):
            raise ValueError("stacked runs may differ only in seed and out_dir")
        if len({Path(c.out_dir).resolve() for c in configs}) != len(configs):
            raise ValueError("stacked runs need one out_dir each")
        self.configs = list(configs)
        self.seeds: list[_Seed] = []
        for index, config in enumerate(configs):
            seed = _Seed(config, advisors, env_factory)
            seed.index = index
            seed.generator = _torch_stream()  # where a single run's target noise would start
            self.seeds.append(seed)

    def run(self, *, resume: bool = True) -> list[TrainResult]:
        """Train every seed for ``total_steps``; the seeds' results, in order.

        With ``resume``, seeds with a checkpoint continue from it: in lockstep when they all
        stopped at the same step, otherwise each alone. Finished seeds are left as they are.
        """
        torch.set_num_threads(self.configs[0].threads)
        retain_freed_memory()
        results: dict[int, TrainResult] = {}
        for index, seed in enumerate(self.seeds):
            complete = seed.prepare(resume=resume)
            if complete is not None:
                results[index] = complete
        pending = [(i, s) for i, s in enumerate(self.seeds) if i not in results]
        if len({seed.step for _, seed in pending}) > 1:
            for index, seed in pending:  # each alone, its torch stream restored too
                if seed.generator is not None:
                    torch.set_rng_state(seed.generator.get_state())
                results[index] = train_in_lockstep([seed])[0]
        elif pending:
            for index, result in zip(
                [i for i, _ in pending], self._run_stacked([s for _, s in pending]), strict=True
            ):
                results[index] = result
        return [results[i] for i in range(len(self.seeds))]

    @staticmethod
    def _run_stacked(seeds: Sequence[_Seed]) -> list[TrainResult]:
        generators = [s.generator or _torch_stream() for s in seeds]
        stack = StackedTD3([s.agent for s in seeds], generators)
        batched_acting = _acts_without_advice(seeds[0].method)
        for index, seed in enumerate(seeds):
            seed.index, seed.stack = index, stack
            if not batched_acting:  # its acting rule reads its learner at every step
                stack.share_weights(index, seed.agent)
            seed._synced_at = seed._weights_at = stack.updates
        updates = _StackUpdates(stack, batched_acting)
        return train_in_lockstep(seeds, updates)


def retain_freed_memory() -> None:
    """Ask glibc's allocator to keep freed memory for reuse (Linux; elsewhere a no-op).

    A stack's activations are megabytes each (10 critics x 1,280 candidate rows x 256 for
    LEA-V with 5 seeds). By default glibc hands blocks that large back to the system when they
    are freed and maps fresh pages for the next update, whose first touch faults; kept, they
    are reused warm. It changes no number, only where memory comes from, for the whole process:
    the stacked trainer calls it, as a training process of its own.
    """
    if not sys.platform.startswith("linux"):
        return
    try:
        libc = ctypes.CDLL("libc.so.6")
    except OSError:  # pragma: no cover - another C library
        return
    m_trim_threshold, m_top_pad, m_mmap_threshold = -1, -2, -3
    libc.mallopt(m_mmap_threshold, 32 << 20)  # the largest value glibc accepts
    libc.mallopt(m_trim_threshold, 1 << 30)
    libc.mallopt(m_top_pad, 64 << 20)


def _cloned(tree: Any) -> Any:
    """``tree`` (dicts and lists of tensors and other values) with every tensor cloned."""
    if torch.is_tensor(tree):
        return tree.clone(memory_format=torch.contiguous_format)
    if isinstance(tree, dict):
        return {key: _cloned(value) for key, value in tree.items()}
    if isinstance(tree, list | tuple):
        return type(tree)(_cloned(value) for value in tree)
    return tree


def _torch_stream() -> torch.Generator:
    """A generator continuing torch's global random stream from where it is now."""
    generator = torch.Generator()
    generator.set_state(torch.get_rng_state())
    return generator


def _shared_part(config: TrainConfig) -> dict[str, Any]:
    defining = run_defining(config.model_dump(mode="json"))
    return {k: v for k, v in defining.items() if k != "seed"}
