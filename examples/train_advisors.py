"""Train the bundled advisor library: TD3 on modified Hopper source tasks.

Each advisor is trained by advice-gym's own TD3 (256x256, the MISSION defaults otherwise) on one
source task of ``adapters.source_tasks``; its best-evaluated actor is written in the native
format to ``advice_gym/zoo/``, with its source task, training steps and measured return (on the
source task) in the metadata.

Run (the files shipped in the package were made with this exact command):
``python examples/train_advisors.py --steps 100000 --seed 0 --workers 2``
"""

from __future__ import annotations

import argparse
import multiprocessing
import shutil
from concurrent.futures import ProcessPoolExecutor
from pathlib import Path

SOURCES = (
    "advice_gym/HopperGravityOneAndHalf-v0",
    "advice_gym/HopperBigFoot-v0",
    "advice_gym/HopperSmallTorso-v0",
)
ZOO = Path(__file__).resolve().parents[1] / "advice_gym" / "zoo"


def train(source: str, steps: int, seed: int, out: Path) -> str:
    """Train one advisor and copy its best actor into the zoo; return a line to print."""
    import adapters.source_tasks  # noqa: F401  (registers the source tasks)
    from advice_gym.algorithms import Trainer, load_config

    name = source.split("/")[-1].removesuffix("-v0")
    config = load_config(
        overrides={
            "env_id": source,
            "total_steps": steps,
            "seed": seed,
            "agent.algorithm": "td3",
            "agent.warmup_steps": 5000,
            "advice.method": "none",
            "eval_every": 5000,
            "eval_episodes": 5,
            "out_dir": str(out / name),
            "progress": False,
            "tensorboard": False,
        }
    )
    result = Trainer(config).run()
    ZOO.mkdir(parents=True, exist_ok=True)
    target = ZOO / f"td3-{name}.safetensors"
    shutil.copy(result.best_student, target)
    return (
        f"{source}: best evaluation return {result.best_return:.1f} "
        f"(final {result.final_return:.1f}) in {result.steps} steps -> {target}"
    )


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--steps", type=int, default=100_000)
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--workers", type=int, default=1, help="parallel trainings")
    parser.add_argument("--out", type=Path, default=Path("runs/advisors"))
    parser.add_argument("--sources", nargs="*", default=list(SOURCES))
    args = parser.parse_args()
    context = multiprocessing.get_context("spawn")
    with ProcessPoolExecutor(max_workers=args.workers, mp_context=context) as pool:
        futures = [pool.submit(train, s, args.steps, args.seed, args.out) for s in args.sources]
        for future in futures:
            print(future.result(), flush=True)


if __name__ == "__main__":
    main()
