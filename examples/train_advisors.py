"""Train the bundled advisor library: TD3 on modified Hopper source tasks.

Each advisor is trained by advice-gym's own TD3 on one source task of
``adapters.source_tasks``; its best-evaluated actor is written in the native format to
``advice_gym/zoo/``, with its source task, training steps and measured return (on the source
task) in the metadata.

Run (the files shipped in the package were made with this exact command):
``python examples/train_advisors.py --steps 100000 --seed 0``
"""

from __future__ import annotations

import argparse
import shutil
from pathlib import Path

import adapters.source_tasks  # noqa: F401  (registers the source tasks)
from advice_gym.algorithms import Trainer, load_config

SOURCES = (
    "advice_gym/HopperGravityOneAndHalf-v0",
    "advice_gym/HopperBigFoot-v0",
    "advice_gym/HopperSmallTorso-v0",
)
ZOO = Path(__file__).resolve().parents[1] / "advice_gym" / "zoo"


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--steps", type=int, default=100_000)
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--out", type=Path, default=Path("runs/advisors"))
    parser.add_argument("--sources", nargs="*", default=list(SOURCES))
    args = parser.parse_args()
    for source in args.sources:
        name = source.split("/")[-1].removesuffix("-v0")
        config = load_config(
            overrides={
                "env_id": source,
                "total_steps": args.steps,
                "seed": args.seed,
                "agent.algorithm": "td3",
                "agent.hidden_sizes": [64, 64],
                "agent.actor_lr": 1e-3,
                "agent.critic_lr": 1e-3,
                "agent.warmup_steps": 5000,
                "advice.method": "none",
                "eval_every": 10_000,
                "eval_episodes": 5,
                "out_dir": str(args.out / name),
                "progress": False,
                "tensorboard": False,
            }
        )
        result = Trainer(config).run()
        ZOO.mkdir(parents=True, exist_ok=True)
        shutil.copy(result.best_student, ZOO / f"td3-{name}.safetensors")
        print(
            f"{source}: return {result.final_return:.1f} after {result.steps} steps "
            f"-> {ZOO / f'td3-{name}.safetensors'}"
        )


if __name__ == "__main__":
    main()
