"""The training loop, shared by every method of `METHODS`.

The loop consumes `GuidedEnv` exactly as any other agent would: it reads
``info["advice"]``, commits to an advisor through `GuidedEnv.commit`, and stores the
executed action ``info["executed_action"]``.

Reproducibility and resuming: every episode starts with ``reset(seed=...)`` derived from the
run's seed and the episode index, so the state of a run between episodes is the agent, the
buffer, the random generators and the counters. Checkpoints are written there (atomically),
and a resumed run continues exactly as an uninterrupted one.
"""

from __future__ import annotations

import time
from collections.abc import Callable, Sequence
from dataclasses import asdict, dataclass
from pathlib import Path
from typing import Any

import gymnasium as gym
import numpy as np
import torch

from advice_gym.advisors.base import Advisor
from advice_gym.advisors.native import save_actor
from advice_gym.algorithms.common.buffer import ReplayBuffer
from advice_gym.algorithms.common.checkpoint import (
    EpisodeBoundary,
    load_checkpoint,
    save_checkpoint,
    to_numpy,
)
from advice_gym.algorithms.common.clock import RunClock
from advice_gym.algorithms.common.config import AdviceConfig, AdviceSchedule, TrainConfig
from advice_gym.algorithms.common.logging import ActingShares, MetricsLogger
from advice_gym.algorithms.common.run_folder import RunFolder
from advice_gym.algorithms.evaluation import episode_seed, evaluate_policies
from advice_gym.algorithms.gate import AdvisorGate, student_value
from advice_gym.algorithms.methods import resolve
from advice_gym.algorithms.resume import (
    PRESENTATION_KEYS,
    ConfigMismatchError,
    check_not_shorter,
    check_resumable,
    config_differences,
    run_defining,
)
from advice_gym.algorithms.run_envs import RunEnvs
from advice_gym.algorithms.td3 import TD3
from advice_gym.envs import make_env
from advice_gym.guided_env import AGENT

__all__ = [
    "ConfigMismatchError",
    "PRESENTATION_KEYS",
    "Trainer",
    "TrainResult",
    "TrainingInterrupted",
    "config_differences",
    "run_defining",
    "train_in_lockstep",
]


@dataclass(frozen=True)
class _Transition:
    """What one env step returned, as the loop needs it."""

    next_obs: Any
    next_info: dict[str, Any]
    terminated: bool
    truncated: bool


@dataclass
class TrainResult:
    """What a run produced."""

    out_dir: Path
    metrics_csv: Path
    checkpoint: Path
    student: Path | None
    """The student as a native advisor file; ``None`` for a method whose policy needs its
    advisors (RPL, A2T: the checkpoint holds it)."""
    best_student: Path | None
    final_return: float
    best_return: float
    steps: int
    train_seconds: float
    """Wall seconds spent training, over every sitting of a resumed run."""
    cpu_seconds: float | None = None
    """CPU seconds of the training process over those sittings, a stack's shared equally by
    its seeds; unlike the wall time, neither a busy machine nor a paused process adds to it
    (``None``: a run finished by a version that did not record it)."""
    already_complete: bool = False
    """The folder held this run finished: nothing was trained."""

    @classmethod
    def of(
        cls,
        folder: RunFolder,
        student: Path | None,
        measured: dict[str, Any],
        *,
        already_complete: bool = False,
    ) -> TrainResult:
        """The result of the run in ``folder``, whose student file is ``student``;
        ``measured`` holds what a done record holds (returns, steps, seconds)."""
        best = folder.best_student_file
        cpu = measured.get("cpu_seconds")
        return cls(
            out_dir=folder.path,
            metrics_csv=folder.metrics_csv,
            checkpoint=folder.checkpoint,
            student=student,
            best_student=best if best.exists() and student is not None else student,
            final_return=float(measured["final_return"]),
            best_return=float(measured["best_return"]),
            steps=int(measured["steps"]),
            train_seconds=float(measured["train_seconds"]),
            cpu_seconds=None if cpu is None else float(cpu),
            already_complete=already_complete,
        )


class Trainer:
    """Train a student on ``config.env_id`` with the method ``config.advice.method``.

    Args:
        config: the run's configuration.
        advisors: the advisor library (loaded advisors; see `adapters.formats.load_library`).
        env_factory: builds the training and evaluation envs (default: `make_env`).
    """

    def __init__(
        self,
        config: TrainConfig,
        advisors: Sequence[Advisor] = (),
        env_factory: Callable[[], gym.Env[Any, Any]] | None = None,
    ) -> None:
        self.config = config
        self.method = resolve(config.advice)
        self.method.check(config.advice, advisors)
        self.factory = env_factory or (lambda: make_env(config.env_id, **config.env_kwargs))
        envs = RunEnvs.build(config, self.method, advisors, self.factory)
        self.env, self.guided, self.eval_env = envs.env, envs.guided, envs.eval_env
        self.eval_guided = envs.eval_guided  # the guided policy's evaluation
        self.action_space, self.observation_space = envs.action_space, envs.observation_space
        self.names = envs.advisor_names
        space, obs_size = self.action_space, int(np.prod(self.observation_space.shape))
        torch.manual_seed(config.seed)
        self.agent: TD3 = self.method.learner(
            obs_size,
            space,
            config.agent,
            config.device,
            **self.method.learner_options(config.advice, advisors),
        )
        if self.method.prepare is not None:
            self.method.prepare(self.agent, advisors, config.advice)
        k = len(self.names)
        self.buffer = ReplayBuffer(
            config.agent.buffer_size,
            obs_size,
            int(np.prod(space.shape)),
            num_advisors=k,
            store_advice=self.method.stores_advice,
            store_next_advice=self.method.stores_next_advice,
        )
        self.gate: AdvisorGate | None = None
        if config.advice.gate is not None and self.guided is not None:
            self.gate = AdvisorGate(
                self.names, config.advice.gate, config.agent.gamma, student_value(self.agent)
            )
        self.rng = np.random.default_rng(config.seed)
        self.schedule = AdviceSchedule(config.advice)
        self.folder = RunFolder(Path(config.out_dir))
        self.step = 0
        self.episode = 0
        self.evaluations = 0
        self.next_checkpoint = config.checkpoint_every
        self.acting = ActingShares(self.names)  # who acted since the last evaluation
        self.rows: list[dict[str, Any]] = []
        self.metrics: dict[str, float] = {}  # the latest update's losses
        self.last_return = float("nan")
        self.best_return = -float("inf")
        self.clock = RunClock()
        self.boundary = EpisodeBoundary()  # see _remember_boundary

    @property
    def out_dir(self) -> Path:
        """The run's folder (``config.out_dir``)."""
        return self.folder.path

    @property
    def checkpoint_path(self) -> Path:
        """The run's checkpoint, in its folder."""
        return self.folder.checkpoint

    # ------------------------------------------------------------------ checkpoints
    def _state(self, *, with_buffer: bool = True) -> dict[str, Any]:
        return {
            "agent": self.agent.state_dict(),
            "buffer": self.buffer.state_dict() if with_buffer else None,
            "rng": self.rng.bit_generator.state,
            "torch_rng": torch.get_rng_state(),
            "counters": {
                "step": self.step,
                "episode": self.episode,
                "evaluations": self.evaluations,
                "next_checkpoint": self.next_checkpoint,
                "last_return": self.last_return,
                "best_return": self.best_return,
                "elapsed_s": self.clock.wall_s,
                "cpu_s": self.clock.cpu_s,
            },
            "window": self.acting.counts.copy(),
            "rows": list(self.rows),
            **({"gate": self.gate.state_dict()} if self.gate is not None else {}),
            "config": self.config.model_dump(mode="json"),
        }

    def _restore(self, state: dict[str, Any]) -> None:
        check_resumable(
            state["config"], self.config, self.checkpoint_path, int(state["counters"]["step"])
        )
        self.agent.load_state_dict(state["agent"])
        self.buffer.load_state_dict(to_numpy(state["buffer"]))
        self.rng.bit_generator.state = state["rng"]
        torch.set_rng_state(state["torch_rng"])
        counters = state["counters"]
        self.step, self.episode = int(counters["step"]), int(counters["episode"])
        self.evaluations = int(counters["evaluations"])
        self.next_checkpoint = int(counters["next_checkpoint"])
        self.last_return = float(counters["last_return"])
        self.best_return = float(counters["best_return"])
        self.clock.restore(wall_s=counters.get("elapsed_s", 0.0), cpu_s=counters.get("cpu_s", 0.0))
        self.acting.counts = np.asarray(state["window"]).astype(np.int64)
        self.rows = [dict(r) for r in state["rows"]]
        if self.gate is not None:
            self.gate.load_state_dict(state["gate"])

    def restore(self, path: Path | None = None) -> None:
        """Load a checkpoint (by default the run's own) into the learner, the buffer, the
        random generators and the counters, writing nothing to the run's folder: to study a
        trained run.

        Raises:
            ConfigMismatchError: the checkpoint holds a run of another configuration.
        """
        self._restore(load_checkpoint(path or self.checkpoint_path))

    # ------------------------------------------------------------------ the loop
    def run(
        self,
        *,
        resume: bool = True,
        stop_after_steps: int | None = None,
        announce: Callable[[str], None] | None = None,
    ) -> TrainResult:
        """Train for ``config.total_steps`` environment steps.

        A folder holding a finished run of the same configuration is left as it is (the
        result says ``already_complete``); one that finished fewer steps is continued from
        its checkpoint, exactly as a run given the larger ``total_steps`` from the start
        would have gone on; an interrupted one resumes from its last checkpoint.

        Args:
            resume: continue from ``out_dir/checkpoint.pt`` if there is one.
            stop_after_steps: stop early after this many steps *without* a checkpoint, as a
                crash would (for tests of resuming).
            announce: called with one line saying whether the run starts, resumes, continues
                or was already complete.

        Raises:
            ConfigMismatchError: ``out_dir`` holds a run of another configuration.
            TrainingInterrupted: Ctrl-C; its message says what the folder kept.
        """
        torch.set_num_threads(self.config.threads)
        complete = self.prepare(resume=resume, announce=announce)
        if complete is not None:
            return complete
        return train_in_lockstep([self], stop_after_steps=stop_after_steps)[0]

    def prepare(
        self, *, resume: bool = True, announce: Callable[[str], None] | None = None
    ) -> TrainResult | None:
        """Before training: the run folder made, a checkpoint restored (with ``resume``) and
        ``config.yaml`` written; the finished run's result when there is nothing to train.

        Raises:
            ConfigMismatchError: ``out_dir`` holds a run of another configuration.
        """
        cfg = self.config
        say = announce or (lambda line: None)
        self.out_dir.mkdir(parents=True, exist_ok=True)
        done = self.folder.done_record() if resume else None
        check_not_shorter(done, cfg, self.out_dir)
        if resume and self.checkpoint_path.exists():
            self._restore(load_checkpoint(self.checkpoint_path))
            if done is not None and int(done["total_steps"]) == cfg.total_steps:
                say(f"{self.out_dir}: already complete ({cfg.total_steps} steps)")
                return self._result(already_complete=True, done=done)
            if done is not None:
                say(
                    f"{self.out_dir}: continuing a run finished at {done['total_steps']} steps "
                    f"to {cfg.total_steps}, from its checkpoint at step {self.step}"
                )
            else:
                say(f"{self.out_dir}: resuming from the checkpoint at step {self.step}")
        else:
            say(f"{self.out_dir}: starting")
        self.folder.clear_done()
        self.folder.write_config(self.config.model_dump(mode="json"))
        return None

    def _write_done(self, result: TrainResult) -> None:
        self.folder.write_done({"total_steps": self.config.total_steps, **asdict(result)})

    def _episodes_done(self) -> bool:
        limit = self.config.max_episodes
        return limit is not None and self.episode >= limit

    def _start(self) -> tuple[Any, dict[str, Any]]:
        """Reset the env for the current episode, and the clock of the steps/s column."""
        self._rate_since, self._rate_step = time.perf_counter(), self.step
        self.metrics = {}
        return self.env.reset(seed=episode_seed(self.config.seed, self.episode))

    def _finished(self) -> bool:
        return self.step >= self.config.total_steps or self._episodes_done()

    def _transition(self, obs: Any, info: dict[str, Any], action: np.ndarray) -> _Transition:
        """Step the env with ``action`` and store what happened."""
        next_obs, reward, terminated, truncated, next_info = self.env.step(action)
        executed = next_info.get("executed_action", action)
        acted = int(next_info.get("acted_by", AGENT))
        self.acting.count(acted)
        if self.gate is not None and self.step >= self.config.agent.warmup_steps:
            self.gate.observe(
                np.asarray(obs),
                acted,
                float(reward),
                np.asarray(next_obs),
                terminated=bool(terminated),
                truncated=bool(truncated),
                student_steps=self.advice_in_force().commitment,
            )
        self.buffer.add(
            obs,
            executed,
            float(reward),
            next_obs,
            bool(terminated),
            advice=(info["advice"], info["advice_valid"]) if self.method.stores_advice else None,
            next_advice=(next_info["advice"], next_info["advice_valid"])
            if self.method.stores_next_advice
            else None,
        )
        self.step += 1
        return _Transition(next_obs, next_info, bool(terminated), bool(truncated))

    def _update_due(self) -> bool:
        agent_cfg = self.config.agent
        return (
            self.step > agent_cfg.warmup_steps
            and len(self.buffer) >= agent_cfg.batch_size
            and self.step % agent_cfg.train_freq == 0
        )

    def _after_step(
        self, transition: _Transition, logger: MetricsLogger
    ) -> tuple[Any, dict[str, Any]]:
        """Snapshots, evaluations, the end of an episode and checkpoints; the next obs."""
        cfg = self.config
        obs, info = transition.next_obs, transition.next_info
        if self.step in cfg.snapshot_steps:
            path = self.out_dir / f"student_step{self.step}.safetensors"
            self._save_student(path, measured=False)
        rate = _rate(self.step - self._rate_step, self._rate_since)
        evaluated = self.step % cfg.eval_every == 0 or self.step == cfg.total_steps
        if evaluated:
            self._evaluate(logger, self.metrics, rate)
        if transition.terminated or transition.truncated:
            self.episode += 1
            if self._episodes_done() and not evaluated:  # the run's last evaluation
                self._evaluate(logger, self.metrics, rate)
            if self.episode in cfg.snapshot_episodes:
                path = self.out_dir / f"student_episode{self.episode}.safetensors"
                self._save_student(path, measured=False)
            if self.step >= self.next_checkpoint:
                self.next_checkpoint = self.step + cfg.checkpoint_every
                self._save_checkpoint()
            self._remember_boundary()
            obs, info = self.env.reset(seed=episode_seed(cfg.seed, self.episode))
        return obs, info

    def _save_checkpoint(self) -> None:
        save_checkpoint(self.checkpoint_path, self._state())

    def _remember_boundary(self) -> None:
        """Keep the state between two episodes (where checkpoints are taken) once the run's
        end is less than an episode away: a longer run continues from there exactly."""
        horizon = getattr(self.env.spec, "max_episode_steps", None)
        if horizon is None or self.config.total_steps - self.step <= horizon:
            self.boundary.remember(self._state(with_buffer=False), len(self.buffer))

    def _save_final_checkpoint(self) -> None:
        """The checkpoint of a finished run: the last state between two episodes, so that a
        run continued to more steps repeats the end of this one exactly and goes on; the
        current state when the buffer has wrapped around since."""
        if not self.boundary.save(self.checkpoint_path, self.buffer):
            self._save_checkpoint()

    def _choose(self, obs: np.ndarray, info: dict[str, Any]) -> np.ndarray:
        """Random during the warm-up and with probability epsilon, else the method's rule."""
        space, agent_cfg = self.action_space, self.config.agent
        if self.step < agent_cfg.warmup_steps:
            return self.rng.uniform(space.low, space.high).astype(np.float32)
        if self.guided is not None and self.guided.committed_advisor is not None:
            return np.zeros(space.shape, np.float32)  # the wrapper executes the advisor's action
        if agent_cfg.epsilon > 0 and self.rng.random() < agent_cfg.epsilon:
            return self.rng.uniform(space.low, space.high).astype(np.float32)
        if self.gate is not None:  # the acting rule sees only the advice the gate offers
            info = self.gate.masked_info(info, self.rng)
        return self._policy_action(obs, info)

    def _policy_action(self, obs: np.ndarray, info: dict[str, Any]) -> np.ndarray:
        """The method's acting rule (a hook for a driver that computes it for many runs)."""
        return self.method.act(self.agent, obs, info, self.guided, self.rng, self.advice_in_force())

    def advice_in_force(self) -> AdviceConfig:
        """The advice configuration at the current step: ``commitment`` and ``reuse_prob`` as
        their schedules (``advice.commitment_schedule``, ``advice.reuse_schedule``) set them."""
        return self.schedule.at(self.step)

    def _evaluate(self, logger: MetricsLogger, metrics: dict[str, float], rate: float) -> None:
        cfg, choice, gate = self.config, self.method.guided_choice, self.gate
        offered = (lambda info: info) if gate is None else gate.evaluation_info
        measured = evaluate_policies(
            self.agent,
            self.eval_env,
            self.eval_guided,
            None
            if choice is None
            else lambda o, i, a: choice(self.agent, o, offered(i), cfg.advice, a),
            episodes=cfg.eval_episodes,
            seed=episode_seed(cfg.seed, 10**6 + self.evaluations),
            gamma=cfg.agent.gamma,
        )
        self.evaluations += 1
        self.last_return = measured.mean_return
        if self.last_return > self.best_return:
            self.best_return = self.last_return
            self._save_student(self.folder.best_student_file)
        row: dict[str, Any] = {"step": self.step, "episodes": self.episode}
        row.update(measured.student_columns(), steps_per_s=round(rate, 1))
        row.update(measured.guided_columns())
        advice = cfg.advice
        if advice.reuse_schedule or advice.commitment_schedule:  # what the schedules set now
            now = self.advice_in_force()
            row["reuse_prob"], row["commitment"] = now.reuse_prob, now.commitment
        row.update(measured.critic_columns())
        row.update({key: round(value, 6) for key, value in metrics.items()})
        guided_return = row.get("eval_return_guided")
        row.update(
            self.agent.after_evaluation(self.last_return, guided_return, measured.guided_lengths)
        )
        if self.gate is not None:
            row.update(self.gate.window_metrics(self.acting.total))
        row.update(self.acting.columns())
        logger.log(row)
        self.rows = logger.rows
        self.acting.reset()

    def _save_student(self, path: Path, *, measured: bool = True) -> Path | None:
        """The current actor in the native advisor format, with its latest evaluation (unless
        ``measured`` is false: a snapshot between evaluations)."""
        advisor = self.agent.student_advisor(f"{self.config.advice.method}-{self.config.env_id}")
        if advisor is None:
            return None
        return save_actor(
            path,
            advisor,
            observation_space=self.observation_space,
            action_space=self.action_space,
            source_task=self.config.env_id,
            training_steps=self.step,
            measured_return=self.last_return if measured else None,
            extra={
                "method": self.config.advice.method,
                "seed": self.config.seed,
                "evaluation_episodes": self.config.eval_episodes,
                "episodes": self.episode,
            },
        )

    def _result(
        self, *, already_complete: bool = False, done: dict[str, Any] | None = None
    ) -> TrainResult:
        if done is not None:  # the finished run's own record: its files are on disk
            kept = self.folder.student_file
            student = kept if kept.exists() else None
            return TrainResult.of(self.folder, student, done, already_complete=already_complete)
        measured = {
            "final_return": self.last_return,
            "best_return": self.best_return,
            "steps": self.step,
            "train_seconds": round(self.clock.wall_s, 1),
            "cpu_seconds": round(self.clock.cpu_s, 1),
        }
        return TrainResult.of(self.folder, self._save_student(self.folder.student_file), measured)


class Updates:
    """How the seeds of `train_in_lockstep` act and learn: each seed's learner on its own
    (this class), or a stack of them (`advice_gym.algorithms.stacked_trainer`)."""

    def before_acting(self, seeds: Sequence[Trainer], observations: Sequence[Any]) -> None:
        """Called before the seeds choose their actions for ``observations``."""

    def update(self, seeds: Sequence[Trainer]) -> None:
        """One gradient step of every seed, on a batch from its own buffer."""
        for seed in seeds:
            agent_cfg = seed.config.agent
            seed.metrics = seed.agent.update(seed.buffer.sample(agent_cfg.batch_size, seed.rng))


def train_in_lockstep(
    seeds: Sequence[Trainer],
    updates: Updates | None = None,
    *,
    stop_after_steps: int | None = None,
) -> list[TrainResult]:
    """The training loop, for one run or several in lockstep: every seed takes one env step,
    then (when due) every seed learns, then each logs, evaluates and checkpoints as its own
    run. The seeds are `Trainer.prepare`'d and at the same step.

    Args:
        seeds: the runs.
        updates: how they learn (default: each with its own learner).
        stop_after_steps: stop early after this many steps *without* a checkpoint, as a
            crash would (for tests of resuming).

    Returns:
        The seeds' results; a run that reached its ``total_steps`` has its done record.

    Raises:
        TrainingInterrupted: Ctrl-C; its message says what the (first) run folder kept.
    """
    updates = updates or Updates()
    lead, cfg = seeds[0], seeds[0].config
    loggers = [
        MetricsLogger(
            s.out_dir, s.rows, tensorboard=s.config.tensorboard, purge_step=s.step or None
        )
        for s in seeds
    ]
    bar = _progress(cfg.total_steps, lead.step, enabled=cfg.progress)
    for seed in seeds:
        seed.clock.start_sitting(sharing=len(seeds))
    finished = False
    try:
        observations = [s._start() for s in seeds]
        while not lead._finished():
            if stop_after_steps is not None and lead.step >= stop_after_steps:
                break
            updates.before_acting(seeds, observations)
            transitions = [
                s._transition(obs, info, s._choose(obs, info))
                for s, (obs, info) in zip(seeds, observations, strict=True)
            ]
            if lead._update_due():
                for _ in range(cfg.agent.gradient_steps):
                    updates.update(seeds)
            observations = [
                s._after_step(t, logger)
                for s, t, logger in zip(seeds, transitions, loggers, strict=True)
            ]
            if lead.step % 100 == 0 or lead.step == cfg.total_steps:
                bar.update(lead.step - bar.n)
                shown = {"seeds": len(seeds)} if len(seeds) > 1 else {}
                bar.set_postfix(**shown, eval=f"{lead.last_return:.1f}")
        else:
            for seed in seeds:
                seed._save_final_checkpoint()
            finished = True
    except KeyboardInterrupt:
        raise TrainingInterrupted(
            lead.folder.what_was_kept(lead.step, lead.config.checkpoint_every)
        ) from None
    finally:
        bar.close()
        for logger in loggers:
            logger.close()
    results = [seed._result() for seed in seeds]
    if finished:
        for seed, result in zip(seeds, results, strict=True):
            seed._write_done(result)
    return results


def _rate(steps: int, since: float) -> float:
    """Steps per second since the ``time.perf_counter()`` value ``since``."""
    return steps / max(time.perf_counter() - since, 1e-9)


class TrainingInterrupted(KeyboardInterrupt):
    """Ctrl-C during a run; the message says what the run folder kept."""


def _progress(total: int, initial: int, *, enabled: bool) -> Any:
    try:
        from tqdm import tqdm
    except ImportError:  # pragma: no cover - depends on the installation
        enabled = False
        tqdm = None
    if not enabled or tqdm is None:
        return _NoProgress(initial)
    return tqdm(total=total, initial=initial, unit="step", dynamic_ncols=True)


class _NoProgress:
    def __init__(self, initial: int) -> None:
        self.n = initial

    def update(self, n: int) -> None:
        self.n += n

    def set_postfix(self, **_: Any) -> None:
        pass

    def close(self) -> None:
        pass
