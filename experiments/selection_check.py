"""How often eq. 5's critic picks the candidate that returns the most, in trained runs.

    python experiments/selection_check.py runs/modern-ablation-hopper/lea-v/strong/*/seed*

For each run folder (its ``config.yaml`` and final ``checkpoint.pt``; published results keep
no checkpoints, so this reads the sweep's own folder), the student's deterministic episodes
give the states; at every ``--every``-th one each candidate (each advisor's advice, the
student's action) is replayed from the simulator state: the advisor for the run's
commitment (IBRL's: one step), then the student, for the critic check's horizon (the
discount weighs the rest below 1%). See `advice_gym.algorithms.selection_check`. Prints one
row per run, as markdown.
"""

from __future__ import annotations

import argparse
import time
from pathlib import Path

import yaml

from adapters.cli import one_line_errors
from adapters.runs import library_for_config
from advice_gym.algorithms.critic_check import CriticCheck
from advice_gym.algorithms.ibrl import IBRL
from advice_gym.algorithms.lea import LEAOptions
from advice_gym.algorithms.methods import read_config
from advice_gym.algorithms.selection_check import SelectionCheck, check_selection
from advice_gym.algorithms.trainer import Trainer
from advice_gym.envs import make_env


def check_run(folder: Path, *, episodes: int, every: int, seed: int) -> SelectionCheck:
    """The selection check of the run in ``folder`` at its final checkpoint."""
    data = yaml.safe_load((folder / "config.yaml").read_text())  # what the trainer wrote
    config = read_config({**data, "out_dir": str(folder), "progress": False})
    advisors = library_for_config(config)
    trainer = Trainer(config, advisors)
    if trainer.eval_guided is None:
        raise ValueError(f"{folder}: its method ({config.advice.method}) chooses no advice")
    trainer.restore()
    options = getattr(trainer.agent, "options", None)
    which = options.selection_critic if isinstance(options, LEAOptions) else "target"
    sim = make_env(config.env_id, **config.env_kwargs).unwrapped
    return check_selection(
        trainer.agent,
        trainer.eval_guided,
        sim,
        episodes=episodes,
        seed=seed,
        every=every,
        commitment=trainer.agent.commitment
        if isinstance(trainer.agent, IBRL)
        else config.advice.commitment,
        horizon=CriticCheck(config.agent.gamma).horizon,
        which=which,
    )


def main(argv: list[str] | None = None) -> None:
    parser = argparse.ArgumentParser(prog=Path(__file__).name, description=__doc__.split("\n")[0])
    parser.add_argument("runs", nargs="+", type=Path, help="run folders (seed<N>)")
    parser.add_argument("--episodes", type=int, default=3, help="student episodes per run")
    parser.add_argument("--every", type=int, default=25, help="check one state in this many")
    parser.add_argument("--seed", type=int, default=2_000_000, help="of the first episode")
    args = parser.parse_args(argv)
    printed_header = False
    for folder in args.runs:
        start = time.perf_counter()
        with one_line_errors(parser.prog):
            check = check_run(folder, episodes=args.episodes, every=args.every, seed=args.seed)
        cells = columns(check)
        if not printed_header:
            print("| run | " + " | ".join(cells) + " | seconds |")
            print("|---|" + "---|" * (len(cells) + 1))
            printed_header = True
        seconds = time.perf_counter() - start
        print(f"| {folder} | " + " | ".join(cells.values()) + f" | {seconds:.0f} |", flush=True)


def columns(check: SelectionCheck) -> dict[str, str]:
    """A row of the table: each column's header and cell."""
    names = check.names
    return {
        "states": str(check.states),
        "hit rate": f"{check.hit_rate:.2f}",
        "regret": f"{check.regret:.1f}",
        "possible gain": f"{check.possible:.1f}",
        "gained": f"{check.gained:.1f}",
        **{f"chosen: {n}": f"{check.chosen[n]:.2f}" for n in names},
        **{f"best: {n}": f"{check.best[n]:.2f}" for n in names},
        **{f"agreement: {n}": f"{check.agreement[n]:.2f}" for n in names[:-1]},
        **{
            f"critic / measured: {n}": f"{check.critic[n]:.1f} / {check.measured[n]:.1f}"
            for n in names
        },
    }


if __name__ == "__main__":
    main()
