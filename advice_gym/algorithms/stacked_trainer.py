"""Several seeds of one run trained in one process, their learners stacked (`StackedTD3`).

Each seed is a `Trainer` of its own, with its env (a `GuidedEnv` for the methods that take
advice), evaluation env, replay buffer, random generators, run folder and metrics, exactly as
a separate run would have them; the stack replaces the per-seed update by one stacked update
of the method's learner, and for methods that act without advice the per-seed actor forward
pass by a batched one. The seeds advance in lockstep, one env step each, then one stacked
update. A method whose acting rule reads the critic (LEA-V, LEA-P, IBRL) or whose learner has
state of its own (JSRL's curriculum) acts with each seed's own learner, into which the stack
writes the seed's networks after every update.

Checkpoints are each seed's own, in the single-run format, written at the seed's episode
ends (a single run's state is reproducible only between episodes). Seeds end episodes at
different steps, so a stack that was stopped cannot continue in lockstep: it continues each
seed alone, as a `Trainer` would, from its last checkpoint.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from pathlib import Path
from typing import Any

import gymnasium as gym
import numpy as np
import torch

from advice_gym.advisors.base import Advisor
from advice_gym.algorithms.common.checkpoint import load_checkpoint, save_checkpoint
from advice_gym.algorithms.common.config import TrainConfig
from advice_gym.algorithms.common.logging import MetricsLogger
from advice_gym.algorithms.composed import ComposedPolicy
from advice_gym.algorithms.methods import Method, resolve, student_act
from advice_gym.algorithms.stacked import StackedTD3
from advice_gym.algorithms.trainer import (
    Trainer,
    TrainResult,
    _NoProgress,
    _progress,
    run_defining,
)

__all__ = ["StackedTrainer", "stackable"]


def stackable(config: TrainConfig) -> str | None:
    """Why runs of ``config`` cannot be stacked, or ``None`` when they can.

    Examples:
        >>> from advice_gym.algorithms import load_config
        >>> stackable(load_config(overrides={"advice.method": "lea-v"})) is None
        True
        >>> stackable(load_config(overrides={"advice.method": "rpl"}))
        "method 'rpl' composes its policy from the advice; it cannot be stacked"
    """
    method = resolve(config.advice)
    if issubclass(method.learner, ComposedPolicy):
        return f"method {method.name!r} composes its policy from the advice; it cannot be stacked"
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

    def sync_weights(self) -> None:
        """Copy this seed's networks out of the stack into ``self.agent`` (once per update)."""
        if self.stack is not None and self._weights_at != self.stack.updates:
            self.stack.copy_weights_into(self.index, self.agent)
            self._weights_at = self.stack.updates

    def sync(self) -> None:
        """Copy this seed's part of the stack, optimiser states too, into ``self.agent``."""
        if self.stack is not None and self._synced_at != self.stack.updates:
            self.stack.copy_into(self.index, self.agent)
            self._synced_at = self._weights_at = self.stack.updates

    def _evaluate(self, logger: MetricsLogger, metrics: dict[str, float], rate: float) -> None:
        self.sync()
        super()._evaluate(logger, metrics, rate)

    def _save_student(self, path: Path, *, measured: bool = True) -> Path | None:
        self.sync()
        return super()._save_student(path, measured=measured)

    def _save_checkpoint(self) -> None:
        self.sync()
        state = self._state()
        if self.stack is not None and self.generator is not None:
            state["torch_rng"] = self.generator.get_state()  # this seed's stream, not torch's
        save_checkpoint(self.checkpoint_path, state)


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
        stopped at the same step, otherwise each alone.
        """
        cfg = self.configs[0]
        torch.set_num_threads(cfg.threads)
        for seed in self.seeds:
            seed.out_dir.mkdir(parents=True, exist_ok=True)
            if resume and seed.checkpoint_path.exists():
                seed._restore(load_checkpoint(seed.checkpoint_path))
                seed.generator = _torch_stream()
        if len({seed.step for seed in self.seeds}) > 1:
            return [self._run_alone(seed) for seed in self.seeds]
        return self._run_stacked()

    @staticmethod
    def _run_alone(seed: _Seed) -> TrainResult:
        """Continue one restored seed as a single run (its torch stream restored too)."""
        if seed.generator is not None:
            torch.set_rng_state(seed.generator.get_state())
        return seed.run(resume=False)  # restored in `run`

    def _run_stacked(self) -> list[TrainResult]:
        cfg, agent_cfg = self.configs[0], self.configs[0].agent
        seeds = self.seeds
        generators = [s.generator or _torch_stream() for s in seeds]
        stack = StackedTD3([s.agent for s in seeds], generators)
        for seed in seeds:
            seed.stack, seed._synced_at, seed._weights_at = stack, stack.updates, stack.updates
        batched_acting = _acts_without_advice(seeds[0].method)
        loggers = [
            MetricsLogger(s.out_dir, s.rows, tensorboard=c.tensorboard, purge_step=s.step or None)
            for s, c in zip(seeds, self.configs, strict=True)
        ]
        bar = _progress(cfg.total_steps, seeds[0].step, enabled=cfg.progress)
        quiet = [_NoProgress(s.step) for s in seeds]
        try:
            observations = [s._start() for s in seeds]
            for seed in seeds:
                seed._sitting_start = seed._rate_since
            lead = seeds[0]
            while not lead._finished():
                if batched_acting and lead.step >= agent_cfg.warmup_steps:
                    means = stack.mean_actions(np.stack([obs for obs, _ in observations]))
                    for seed, mean in zip(seeds, means, strict=True):
                        seed.mean_action = mean
                elif not batched_acting:
                    for seed in seeds:
                        seed.sync_weights()  # its acting rule reads its own networks
                transitions = [
                    s._transition(obs, info, s._choose(obs, info))
                    for s, (obs, info) in zip(seeds, observations, strict=True)
                ]
                if lead._update_due():
                    for _ in range(agent_cfg.gradient_steps):
                        batches = [s.buffer.sample(agent_cfg.batch_size, s.rng) for s in seeds]
                        for seed, metrics in zip(seeds, stack.update(batches), strict=True):
                            seed.metrics = metrics
                observations = [
                    s._after_step(t, logger, q)
                    for s, t, logger, q in zip(seeds, transitions, loggers, quiet, strict=True)
                ]
                if lead.step % 100 == 0 or lead.step == cfg.total_steps:
                    bar.update(lead.step - bar.n)
                    bar.set_postfix(seeds=len(seeds), eval=f"{lead.last_return:.1f}")
            for seed in seeds:
                seed._save_checkpoint()
        finally:
            bar.close()
            for logger in loggers:
                logger.close()
        return [seed._result() for seed in seeds]


def _torch_stream() -> torch.Generator:
    """A generator continuing torch's global random stream from where it is now."""
    generator = torch.Generator()
    generator.set_state(torch.get_rng_state())
    return generator


def _shared_part(config: TrainConfig) -> dict[str, Any]:
    defining = run_defining(config.model_dump(mode="json"))
    return {k: v for k, v in defining.items() if k != "seed"}
