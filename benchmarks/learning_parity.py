"""Learning parity: advice-gym's DDPG and TD3 against Stable-Baselines3's, same hyperparameters.

Both libraries train with the same :func:`hyperparameters` (SB3's TD3 defaults, and DDPG as
TD3 with one critic, no policy delay and no target smoothing, as SB3 defines it), on
each task and seed. Policies are saved at fixed steps during training (ours as the trainer's
student snapshots, SB3's with ``model.save``) and every one is evaluated afterwards by the
same function: :func:`adapters.source_tasks.measure.measure_advisor`, deterministic, on the
same evaluation seeds.

Runs train under ``--out`` (checkpoints, saved policies); each finished run's ``metrics.csv``
and ``run.json`` are also copied under ``--into``, where the report is written. A run whose
``metrics.csv`` is under either is skipped, so the sweep resumes from what was published:

    python benchmarks/learning_parity.py --steps 100000 --seeds 0 1 2 3 4 --jobs 2 \\
        --out runs/parity --into docs/results/learning-parity
    python benchmarks/learning_parity.py --report-only --out runs/parity \\
        --into docs/results/learning-parity

``--stack-seeds S`` trains up to ``S`` of our seeds of a task and algorithm in one process,
their networks stacked (`StackedTrainer`); each run's ``run.json`` then lists the seeds it
was trained with (``stacked_with_seeds``).

The report gives, per task and algorithm, each library's final return (the mean of the last
``--last`` saved policies' evaluations, per seed) as an interquartile mean with a
stratified-bootstrap 95% confidence interval, and the probability that ours is better
(rliable); then each library's IQM at fixed steps of training, and learning curves.
"""

from __future__ import annotations

import argparse
import csv
import json
import multiprocessing
import shutil
import time
import warnings
from collections.abc import Sequence
from concurrent.futures import ProcessPoolExecutor, as_completed
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING, Any, cast

import numpy as np

from adapters.sweeps.machine import describe_machine

if TYPE_CHECKING:
    from stable_baselines3 import TD3

    from advice_gym.algorithms import TrainConfig

HYPERPARAMETERS: dict[str, Any] = {
    "hidden_sizes": (256, 256),
    "learning_rate": 3e-4,
    "batch_size": 256,
    "buffer_size": 1_000_000,
    "tau": 0.005,
    "gamma": 0.99,
    "learning_starts": 1000,  # uniform random actions first, in both libraries
    "exploration_noise": 0.1,  # Gaussian std, in units of half the action range
    "target_policy_noise": 0.2,
    "target_noise_clip": 0.5,
    "policy_delay": 2,
    "n_critics": 2,
}
"""TD3's hyperparameters; :func:`hyperparameters` gives each algorithm's."""
DDPG_CHANGES: dict[str, Any] = {"n_critics": 1, "policy_delay": 1, "target_policy_noise": 0.0}
"""DDPG as SB3 defines it: TD3 with one critic, no policy delay and no target smoothing."""
LIBRARIES = ("ours", "sb3")
ALGORITHMS = ("ddpg", "td3")
EVAL_SEED = 100_000
"""Evaluation episodes are reset with seeds ``EVAL_SEED, EVAL_SEED + 1, ...``."""
FIXED_POINTS = 5
"""The report's table of return during training has at most this many steps."""
EPISODE_COLUMNS = ("eval_length", "eval_x_distance")
"""What a saved policy's evaluation records beside its return (older results lack them)."""
UNRECORDED = "not recorded"
"""The machine of a ``run.json`` written before runs recorded it."""
RESULT_FILES = ("metrics.csv", "run.json")
"""A finished run's results; the rest of its folder (checkpoints, policies) stays under --out."""


def hyperparameters(algorithm: str) -> dict[str, Any]:
    """What a run of ``algorithm`` trains with, in both libraries, as its ``run.json`` records."""
    return {**HYPERPARAMETERS, **(DDPG_CHANGES if algorithm == "ddpg" else {})}


@dataclass(frozen=True)
class ParityRun:
    env_id: str
    algorithm: str
    library: str
    seed: int
    steps: int
    snapshot_every: int
    eval_episodes: int
    root: Path

    @property
    def folder(self) -> Path:
        return self.root / self.env_id / self.algorithm / self.library / f"seed{self.seed}"

    @property
    def snapshots(self) -> list[int]:
        return list(range(self.snapshot_every, self.steps + 1, self.snapshot_every))

    @property
    def saved_policies(self) -> dict[int, Path]:
        """The file of the policy saved at each snapshot step (the trainer's or SB3's name)."""
        name = "student_step{}.safetensors" if self.library == "ours" else "model_step{}.zip"
        return {s: self.folder / "train" / name.format(s) for s in self.snapshots}

    def published(self, into: Path) -> Path:
        """The folder under ``into`` that holds this run's ``RESULT_FILES`` once it is done."""
        return into / self.folder.relative_to(self.root)


def ours_config(run: ParityRun) -> TrainConfig:
    """advice-gym's configuration of ``run``: its :func:`hyperparameters` in the trainer's keys."""
    from advice_gym.algorithms import load_config

    hp = hyperparameters(run.algorithm)
    return load_config(
        overrides={
            "env_id": run.env_id,
            "seed": run.seed,
            "total_steps": run.steps,
            "eval_every": run.steps,  # the comparison evaluates the snapshots instead
            "eval_episodes": 1,
            "snapshot_steps": run.snapshots,
            "out_dir": str(run.folder / "train"),
            "progress": False,
            "tensorboard": False,
            "advice.method": "none",
            "agent.algorithm": run.algorithm,
            "agent.hidden_sizes": list(hp["hidden_sizes"]),
            "agent.actor_lr": hp["learning_rate"],
            "agent.critic_lr": hp["learning_rate"],
            "agent.batch_size": hp["batch_size"],
            "agent.buffer_size": hp["buffer_size"],
            "agent.tau": hp["tau"],
            "agent.gamma": hp["gamma"],
            "agent.warmup_steps": hp["learning_starts"],
            "agent.exploration_noise": hp["exploration_noise"],
            "agent.target_policy_noise": hp["target_policy_noise"],
            "agent.target_noise_clip": hp["target_noise_clip"],
            "agent.policy_delay": hp["policy_delay"],
            "agent.n_critics": hp["n_critics"],
        }
    )


def train_ours(run: ParityRun) -> float:
    """Train advice-gym's learner, saving ``run.saved_policies``; the seconds it took.

    A run stopped part-way resumes from its checkpoint; the seconds cover every sitting.
    """
    from advice_gym.algorithms import Trainer

    result = Trainer(ours_config(run), []).run()
    return result.train_seconds


def sb3_model(run: ParityRun) -> TD3:
    """Stable-Baselines3's learner for ``run``, untrained: its :func:`hyperparameters`.

    DDPG is SB3's ``TD3`` with ``DDPG_CHANGES``. That is ``stable_baselines3.DDPG``, which
    removes the target smoothing by clipping its noise to 0 where this sets the noise to 0.
    """
    import gymnasium as gym
    import stable_baselines3 as sb3
    from stable_baselines3.common.noise import NormalActionNoise

    hp = hyperparameters(run.algorithm)
    env = gym.make(run.env_id)
    act_size = int(np.prod(env.action_space.shape or ()))
    return sb3.TD3(
        "MlpPolicy",
        env,
        learning_rate=hp["learning_rate"],
        buffer_size=hp["buffer_size"],
        learning_starts=hp["learning_starts"],
        batch_size=hp["batch_size"],
        tau=hp["tau"],
        gamma=hp["gamma"],
        train_freq=1,
        gradient_steps=1,
        action_noise=NormalActionNoise(
            np.zeros(act_size), hp["exploration_noise"] * np.ones(act_size)
        ),
        policy_delay=hp["policy_delay"],
        target_policy_noise=hp["target_policy_noise"],
        target_noise_clip=hp["target_noise_clip"],
        policy_kwargs={"net_arch": list(hp["hidden_sizes"]), "n_critics": hp["n_critics"]},
        seed=run.seed,
        device="cpu",
    )


def train_sb3(run: ParityRun) -> float:
    """Train Stable-Baselines3's learner, saving ``run.saved_policies``; the seconds it took.

    A run stopped part-way starts again from the beginning.
    """
    from stable_baselines3.common.callbacks import BaseCallback

    files = run.saved_policies

    class Snapshots(BaseCallback):
        def _on_step(self) -> bool:
            if self.num_timesteps in files:
                self.model.save(files[self.num_timesteps])
            return True

    model = sb3_model(run)
    (run.folder / "train").mkdir(parents=True, exist_ok=True)
    start = time.perf_counter()
    model.learn(run.steps, callback=Snapshots())
    return time.perf_counter() - start


def evaluate(run: ParityRun, files: dict[int, Path]) -> list[dict[str, float]]:
    """The same evaluation for both libraries: each saved policy alone, deterministic."""
    import gymnasium as gym

    from adapters.formats import load_advisor
    from adapters.source_tasks.measure import measure_advisor

    env = gym.make(run.env_id)
    rows = []
    for step, path in sorted(files.items()):
        advisor = load_advisor(
            "native" if run.library == "ours" else "sb3",
            path,
            observation_space=cast(gym.spaces.Box, env.observation_space),
            action_space=cast(gym.spaces.Box, env.action_space),
        )
        measured = measure_advisor(
            advisor, lambda: gym.make(run.env_id), episodes=run.eval_episodes, seed=EVAL_SEED
        )
        row = {"step": step, "eval_return": measured["return"], "eval_length": measured["length"]}
        if "x_distance" in measured:  # how far the body went: a fall and a hop can score alike
            row["eval_x_distance"] = measured["x_distance"]
        rows.append(row)
    return rows


def _write_metrics(run: ParityRun, rows: list[dict[str, float]]) -> None:
    metrics = run.folder / "metrics.csv"
    partial = metrics.with_suffix(".partial")
    with partial.open("w", newline="") as handle:
        writer = csv.DictWriter(handle, fieldnames=list(rows[0]))
        writer.writeheader()
        writer.writerows(rows)
    partial.replace(metrics)


def _done(run: ParityRun, into: Path) -> bool:
    """Whether ``run``'s ``metrics.csv`` is in its folder or published under ``into``."""
    return (run.folder / "metrics.csv").exists() or (run.published(into) / "metrics.csv").exists()


def _record(run: ParityRun, train_seconds: float, stacked_with: Sequence[int] = ()) -> None:
    """Evaluate a trained run's saved policies and write its ``run.json`` and metrics."""
    rows = evaluate(run, run.saved_policies)
    info: dict[str, Any] = {
        "train_seconds": round(train_seconds, 1),
        "machine": describe_machine(),
        "hyperparameters": hyperparameters(run.algorithm),
    }
    if stacked_with:
        info["stacked_with_seeds"] = list(stacked_with)
    (run.folder / "run.json").write_text(json.dumps(info) + "\n")
    _write_metrics(run, rows)  # last: its presence marks the run done


def run_one(run: ParityRun, into: Path) -> str:
    """Train and evaluate one run unless it is done; ``"done"`` or ``"skipped"``.

    A run is done when its ``metrics.csv`` is in its folder or published under ``into``.
    """
    import torch

    if _done(run, into):
        return "skipped"
    torch.set_num_threads(1)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")  # SB3's and MuJoCo's notices; the numbers are the point
        train_seconds = (train_ours if run.library == "ours" else train_sb3)(run)
    _record(run, train_seconds)
    return "done"


def run_stack(runs: Sequence[ParityRun], into: Path) -> str:
    """Train our runs of one task and algorithm (several seeds) stacked in this process
    (`StackedTrainer`), then evaluate each as `run_one` does; ``"done"`` or ``"skipped"``.

    Seeds already done are left out; a job with one run left is `run_one`. A stack stopped
    part-way continues each seed alone from its checkpoint, as the stacked trainer does.
    """
    import torch

    from advice_gym.algorithms import StackedTrainer

    pending = [run for run in runs if not _done(run, into)]
    if len(pending) <= 1:
        return run_one(pending[0] if pending else runs[0], into)
    if {(r.env_id, r.algorithm, r.library) for r in pending} != {
        (pending[0].env_id, pending[0].algorithm, "ours")
    }:
        raise ValueError("a stack holds our runs of one task and algorithm")
    torch.set_num_threads(1)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        results = StackedTrainer([ours_config(run) for run in pending], []).run()
    seeds = [run.seed for run in pending]
    for run, result in zip(pending, results, strict=True):
        _record(run, result.train_seconds, [s for s in seeds if s != run.seed])
    return "done"


def jobs_of(runs: Sequence[ParityRun], stack_seeds: int) -> list[list[ParityRun]]:
    """``runs`` as jobs: our seeds of a task and algorithm in groups of up to
    ``stack_seeds``, SB3's runs alone."""
    jobs: list[list[ParityRun]] = []
    open_jobs: dict[tuple[str, str], list[ParityRun]] = {}
    for run in runs:
        key = (run.env_id, run.algorithm)
        job = open_jobs.get(key) if run.library == "ours" else None
        if job is not None and len(job) < stack_seeds:
            job.append(run)
            continue
        jobs.append([run])
        if run.library == "ours":
            open_jobs[key] = jobs[-1]
    return jobs


def _work(job: Sequence[ParityRun], into: Path, reevaluating: bool) -> str:
    """One job of the pool: ``job``'s runs trained (stacked when several), or re-evaluated."""
    if reevaluating:
        return ", ".join(reevaluate(run, into) for run in job)
    return run_stack(job, into)


def reevaluate(run: ParityRun, into: Path) -> str:
    """Evaluate a finished run's saved policies again, as :func:`evaluate` does now.

    For results recorded before ``evaluate`` kept a column: the returns must come out as
    recorded (the evaluation is deterministic), or nothing is rewritten. ``"reevaluated"``,
    or ``"skipped"`` when the run is not finished.
    """
    import torch

    recorded = run.folder / "metrics.csv"
    if not recorded.exists():
        recorded = run.published(into) / "metrics.csv"
    if not recorded.exists():
        return "skipped"
    torch.set_num_threads(1)
    files = run.saved_policies
    missing = [str(path) for path in files.values() if not path.exists()]
    if missing:
        raise FileNotFoundError(f"saved policies are gone: {', '.join(missing)}")
    rows = evaluate(run, files)
    steps, returns = _read(recorded.parent)
    again = np.array([row["eval_return"] for row in rows])
    if steps.tolist() != [row["step"] for row in rows] or not np.array_equal(returns, again):
        raise ValueError(f"{recorded}: the returns evaluated again differ from those recorded")
    if not (run.folder / "run.json").exists():
        shutil.copyfile(recorded.parent / "run.json", run.folder / "run.json")
    _write_metrics(run, rows)
    return "reevaluated"


def publish(out: Path, into: Path) -> None:
    """Copy every finished run's ``RESULT_FILES`` from under ``out`` to the same place under
    ``into`` (nothing to do when they are the same folder)."""
    if out.resolve() == into.resolve():
        return
    for metrics in out.glob("*/*/*/seed*/metrics.csv"):
        target = into / metrics.parent.relative_to(out)
        target.mkdir(parents=True, exist_ok=True)
        for name in RESULT_FILES:
            shutil.copyfile(metrics.parent / name, target / name)


def _read(folder: Path, column: str = "eval_return") -> tuple[np.ndarray, np.ndarray]:
    """A run's steps and one column of its ``metrics.csv`` (NaN where it was not recorded)."""
    rows = list(csv.DictReader((folder / "metrics.csv").open()))
    return (
        np.array([float(r["step"]) for r in rows]),
        np.array([float(r.get(column) or "nan") for r in rows]),
    )


def parity_verdicts(into: Path, algorithm: str = "td3", last: int = 3) -> dict[str, str]:
    """Per task of ``into``: whether our IQM lies inside SB3's 95% interval, from the finals of
    the runs published there, as the report computes them (``"-"`` where a side is missing).

    Examples:
        >>> parity_verdicts(Path("/nonexistent"))
        {}
    """
    from adapters.sweeps.statistics import iqm_intervals

    finals: dict[str, dict[str, list[float]]] = {}
    for metrics in sorted(into.glob(f"*/{algorithm}/*/seed*/metrics.csv")):
        env_id, _, library = metrics.parts[-5:-2]
        _, returns = _read(metrics.parent)
        finals.setdefault(env_id, {}).setdefault(library, []).append(float(returns[-last:].mean()))
    verdicts = {}
    for env_id, per_library in sorted(finals.items()):
        if set(per_library) != set(LIBRARIES):
            verdicts[env_id] = "-"
            continue
        intervals = iqm_intervals({lib: np.array(v) for lib, v in per_library.items()})
        ours, (_, low, high) = intervals["ours"][0], intervals["sb3"]
        inside = low <= ours <= high
        verdicts[env_id] = f"{ours:.0f} {'inside' if inside else 'outside'} [{low:.0f}, {high:.0f}]"
    return verdicts


def report(into: Path, last: int) -> Path:
    """Write ``report.md`` and ``curves.png`` into ``into`` from the runs published there."""
    from adapters.sweeps.statistics import iqm_intervals, probability_of_improvement

    found: dict[tuple[str, str, str], list[tuple[np.ndarray, np.ndarray]]] = {}
    episodes: dict[tuple[str, str, str], list[tuple[float, float]]] = {}
    seconds: dict[tuple[str, str, str, str], list[tuple[int, float]]] = {}  # by machine too
    seeds: dict[tuple[str, str], set[int]] = {}  # by task and algorithm
    for metrics in sorted(into.glob("*/*/*/seed*/metrics.csv")):
        env_id, algorithm, library = metrics.parts[-5:-2]
        found.setdefault((env_id, algorithm, library), []).append(_read(metrics.parent))
        length, distance = (_read(metrics.parent, c)[1][-last:].mean() for c in EPISODE_COLUMNS)
        episodes.setdefault((env_id, algorithm, library), []).append((length, distance))
        info = json.loads((metrics.parent / "run.json").read_text())
        machine_name = info.get("machine", UNRECORDED)
        seed = int(metrics.parent.name.removeprefix("seed"))
        seconds.setdefault((env_id, algorithm, library, machine_name), []).append(
            (seed, info["train_seconds"])
        )
        seeds.setdefault((env_id, algorithm), set()).add(seed)
    if not found:
        raise SystemExit(f"{into}: no finished run")

    def iqm_with_interval(per_library: dict[str, np.ndarray]) -> dict[str, str]:
        return {
            lib: f"{estimate:.0f} [{low:.0f}, {high:.0f}]"
            for lib, (estimate, low, high) in iqm_intervals(per_library).items()
        }

    tasks = sorted({(e, a) for e, a, _ in found})
    steps = max(int(s[-1]) for runs in found.values() for s, _ in runs)
    commands = [
        f"`python benchmarks/learning_parity.py --envs {env_id} --algorithms {algorithm} "
        f"--seeds {' '.join(map(str, sorted(seeds[(env_id, algorithm)])))} --steps {steps} "
        f"--last {last}`"
        for env_id, algorithm in tasks
    ]
    lines = [
        "# Learning parity: advice-gym against Stable-Baselines3",
        "",
        "Commands, one per task and algorithm with the seeds it has:",
        "",
        *(f"- {c}" for c in commands),
        "",
        "Final return per seed: the mean of the evaluations of the last "
        f"{last} saved policies (each deterministic, on the same evaluation seeds). IQM over "
        "seeds with a stratified-bootstrap 95% CI; P(ours > SB3) with its CI (rliable), "
        "once each library has two seeds.",
        "",
        "| task | algorithm | library | seeds | final per seed | final, mean ± std | "
        "IQM [95% CI] | P(ours > SB3) |",
        "|---|---|---|---|---|---|---|---|",
    ]
    saved = sorted(set.intersection(*(set(st.tolist()) for r in found.values() for st, _ in r)))
    stride = -(-len(saved) // FIXED_POINTS)  # at most FIXED_POINTS columns, the last step last
    points = saved[::-1][::stride][::-1]
    by_step = [
        "",
        "Return during training: each library's IQM [95% CI] over seeds of the evaluation of "
        "the policy saved at that step.",
        "",
        "| task | algorithm | library | " + " | ".join(f"{q:,.0f}" for q in points) + " |",
        "|---|---|---|" + "---|" * len(points),
    ]
    how_far = [
        "",
        "What the final policies do, per seed, over the same evaluations as the final return: "
        "the mean episode length in steps, and the distance the body moved forward (final "
        "minus initial `x_position`, where the task reports it): standing still, a lunge "
        "and a hop can score alike.",
        "",
        "| task | algorithm | library | episode length | forward distance |",
        "|---|---|---|---|---|",
    ]
    for env_id, algorithm in tasks:
        runs = {
            lib: found[(env_id, algorithm, lib)]
            for lib in LIBRARIES
            if (env_id, algorithm, lib) in found
        }
        finals = {lib: np.array([ret[-last:].mean() for _, ret in r]) for lib, r in runs.items()}
        final_iqm = iqm_with_interval(finals)
        better = "-"  # a comparison needs at least two seeds of each library
        if len(finals) == 2 and min(map(len, finals.values())) >= 2:
            p, low, high = probability_of_improvement(finals["ours"], finals["sb3"])
            better = f"{p:.2f} [{low:.2f}, {high:.2f}]"
        at_step = [
            iqm_with_interval(
                {lib: np.array([ret[st == q][0] for st, ret in r]) for lib, r in runs.items()}
            )
            for q in points
        ]
        for lib, f in finals.items():
            per_seed = ", ".join(f"{x:.0f}" for x in f)
            lines.append(
                f"| {env_id} | {algorithm} | {lib} | {len(f)} | {per_seed} | "
                f"{f.mean():.0f} ± {f.std():.0f} | {final_iqm[lib]} | "
                f"{better if lib == 'ours' else ''} |"
            )
            cells = " | ".join(at_q[lib] for at_q in at_step)
            by_step.append(f"| {env_id} | {algorithm} | {lib} | {cells} |")
            per_seed_episodes = episodes[(env_id, algorithm, lib)]
            length = ", ".join(_cell(x, ".0f") for x, _ in per_seed_episodes)
            distance = ", ".join(_cell(x, ".2f") for _, x in per_seed_episodes)
            how_far.append(f"| {env_id} | {algorithm} | {lib} | {length} | {distance} |")
    timing = [
        "",
        "Training time of a run, by the machine it trained on (as its `run.json` records; "
        "the time of every sitting of a resumed run), with whatever else ran beside it.",
        "",
        "| task | algorithm | library | machine | seeds | train minutes per run |",
        "|---|---|---|---|---|---|",
    ]
    for (env_id, algorithm, lib, machine_name), times in sorted(seconds.items()):
        on_machine = ", ".join(str(seed) for seed, _ in sorted(times))
        minutes = ", ".join(f"{t / 60:.1f}" for _, t in sorted(times))
        timing.append(
            f"| {env_id} | {algorithm} | {lib} | {machine_name} | {on_machine} | {minutes} |"
        )
    lines += [*by_step, *how_far, *timing, "", "![learning curves](curves.png)", ""]
    _plot(found, tasks, into / "curves.png")
    path = into / "report.md"
    path.write_text("\n".join(lines))
    return path


def _cell(x: float, spec: str) -> str:
    return "-" if np.isnan(x) else format(x, spec)


def _plot(found: dict[Any, Any], tasks: list[tuple[str, str]], path: Path) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(1, len(tasks), figsize=(4.5 * len(tasks), 3.4), squeeze=False)
    for ax, (env_id, algorithm) in zip(axes[0], tasks, strict=True):
        for lib in LIBRARIES:
            runs = found.get((env_id, algorithm, lib))
            if not runs:
                continue
            n = min(len(r) for _, r in runs)
            curves = np.stack([r[:n] for _, r in runs])
            steps = runs[0][0][:n]
            mean, std = curves.mean(axis=0), curves.std(axis=0)
            ax.plot(steps, mean, label=f"{lib} ({len(runs)} seeds)")
            ax.fill_between(steps, mean - std, mean + std, alpha=0.2)
        ax.set_title(f"{env_id} {algorithm}", fontsize=9)
        ax.set_xlabel("environment steps")
        ax.set_ylabel("return (deterministic)")
        ax.legend(fontsize=7)
    fig.suptitle("mean ± std over seeds, no smoothing", fontsize=9)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--envs", nargs="+", default=["Hopper-v5", "Walker2d-v5"])
    parser.add_argument("--algorithms", nargs="+", default=list(ALGORITHMS), choices=ALGORITHMS)
    parser.add_argument("--libraries", nargs="+", default=list(LIBRARIES), choices=LIBRARIES)
    parser.add_argument("--seeds", nargs="+", type=int, default=[0, 1, 2, 3, 4])
    parser.add_argument("--steps", type=int, default=100_000)
    parser.add_argument("--snapshot-every", type=int, default=10_000)
    parser.add_argument("--eval-episodes", type=int, default=10)
    parser.add_argument("--last", type=int, default=3, help="saved policies in the final return")
    parser.add_argument("--jobs", type=int, default=2)
    parser.add_argument("--out", type=Path, default=Path("runs/parity"))
    parser.add_argument(
        "--into",
        type=Path,
        help="where finished runs' results and the report go (default: --out)",
    )
    parser.add_argument(
        "--stack-seeds",
        type=int,
        default=1,
        metavar="S",
        help="train up to S of our seeds of a task and algorithm in one process, stacked",
    )
    parser.add_argument("--report-only", action="store_true")
    parser.add_argument(
        "--reevaluate",
        action="store_true",
        help="evaluate finished runs' saved policies again (under --out) instead of training",
    )
    args = parser.parse_args()
    runs = [
        ParityRun(
            env_id,
            algorithm,
            library,
            seed,
            args.steps,
            args.snapshot_every,
            args.eval_episodes,
            args.out,
        )
        for seed in args.seeds
        for env_id in args.envs
        for algorithm in args.algorithms
        for library in args.libraries
    ]
    into: Path = args.into or args.out
    failed = 0
    if not args.report_only:
        start = time.perf_counter()
        context = multiprocessing.get_context("spawn")
        with ProcessPoolExecutor(max_workers=args.jobs, mp_context=context) as pool:
            futures = {
                pool.submit(_work, job, into, args.reevaluate): job
                for job in jobs_of(runs, max(1, args.stack_seeds))
            }
            for future in as_completed(futures):
                folders = ", ".join(str(run.folder) for run in futures[future])
                try:
                    print(f"{future.result()}: {folders}", flush=True)
                except Exception as error:  # one job's failure does not stop the others
                    failed += len(futures[future])
                    print(f"failed: {folders}: {type(error).__name__}: {error}", flush=True)
                publish(args.out, into)  # at once, so a stopped sweep keeps what it finished
        print(f"wall time {(time.perf_counter() - start) / 60:.1f} min")
    publish(args.out, into)
    print(f"report: {report(into, args.last)}")
    if failed:
        raise SystemExit(f"{failed} run(s) failed; see above")


if __name__ == "__main__":
    main()
