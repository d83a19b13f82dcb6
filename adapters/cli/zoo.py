"""``advice-gym zoo``: list the shipped advisors, or remake them from their recipes.

``advice-gym zoo`` prints the manifest. ``advice-gym zoo build NAME... --into advice_gym/zoo``
trains each recipe's run (resumable: run it again to continue an interrupted one), copies the
advisors it ships into the zoo folder, measures them on their source task and their target,
and writes their manifest entries.
"""

from __future__ import annotations

import argparse
import hashlib
import json
from functools import partial
from pathlib import Path
from typing import Any

__all__ = ["add_parser", "build_recipe", "run"]

MEASURE_EPISODES = 10
MEASURE_GAMMA = 0.99


def add_parser(commands: Any) -> argparse.ArgumentParser:
    """Add the ``zoo`` command to ``commands`` (an argparse subparsers object)."""
    from adapters.cli.help import HelpFormatter

    parser: argparse.ArgumentParser = commands.add_parser(
        "zoo",
        help="list the shipped advisors, or remake them (zoo build NAME)",
        formatter_class=HelpFormatter,
    )
    parser.add_argument(
        "action",
        nargs="?",
        choices=["list", "build"],
        default="list",
        help="list: the shipped advisors and their measured returns; build: train recipes and "
        "ship their advisors",
    )
    parser.add_argument(
        "names",
        nargs="*",
        help="list: patterns the advisors' names must match (a part of the name, or a glob "
        "such as 'td3-*'); build: recipe names",
    )
    parser.add_argument(
        "--all", action="store_true", help="build: every recipe (hours of training)"
    )
    parser.add_argument("--into", type=Path, help="build: the zoo folder to write to")
    parser.add_argument(
        "--runs", type=Path, default=Path("runs/zoo"), help="build: where the training runs go"
    )
    parser.add_argument("--quiet", action="store_true", help="no progress bar")
    parser.add_argument("--markdown", action="store_true", help="list: as a markdown table")
    return parser


def _load_recipe(name: str) -> dict[str, Any]:
    import yaml

    from advice_gym.zoo import recipe_files

    recipes = recipe_files()
    if name not in recipes:
        raise ValueError(f"no zoo recipe named {name!r}; the recipes: {', '.join(recipes)}")
    recipe = yaml.safe_load(recipes[name].read_text())
    for key in ("target", "ships", "train"):
        if key not in recipe:
            raise ValueError(f"zoo recipe {recipes[name]} has no {key!r}")
    return dict(recipe)


def _finished(checkpoint: Path, total_steps: int, max_episodes: int | None) -> bool:
    if not checkpoint.exists():
        return False
    from advice_gym.algorithms.common.checkpoint import load_checkpoint

    counters = load_checkpoint(checkpoint)["counters"]
    return int(counters["step"]) >= total_steps or (
        max_episodes is not None and int(counters["episode"]) >= max_episodes
    )


def _train_seconds(run_dir: Path) -> float | None:
    """The run's training wall time: recorded in its checkpoint, or (for runs written before
    the trainer recorded it, never resumed) its steps over the steps/s of its last metrics."""
    import csv

    from advice_gym.algorithms.common.checkpoint import load_checkpoint

    checkpoint = run_dir / "checkpoint.pt"
    if not checkpoint.exists():
        return None
    seconds = load_checkpoint(checkpoint)["counters"].get("elapsed_s")
    if seconds is not None:
        return round(float(seconds), 1)
    with (run_dir / "metrics.csv").open() as handle:
        last = list(csv.DictReader(handle))[-1]
    return round(float(last["step"]) / float(last["steps_per_s"]), 1)


def build_recipe(
    name: str, into: Path, runs: Path, *, progress: bool = True
) -> list[dict[str, Any]]:
    """Train (or resume) one recipe's run and ship its advisors into ``into``.

    Returns:
        The manifest entries written, one per shipped advisor.
    """
    from adapters.source_tasks import make_task
    from adapters.source_tasks.measure import measure_advisor
    from advice_gym import load_actor
    from advice_gym.algorithms import Trainer, load_config
    from advice_gym.files import atomic_write

    recipe = _load_recipe(name)
    run_dir = runs / name
    config = load_config(
        overrides={
            **recipe["train"],
            "out_dir": str(run_dir),
            "progress": progress,
            "tensorboard": False,
        }
    )
    if not _finished(run_dir / "checkpoint.pt", config.total_steps, config.max_episodes):
        factory = partial(make_task, config.env_id, **config.env_kwargs)
        Trainer(config, env_factory=factory).run()
    entries = []
    for shipped, student in recipe["ships"].items():
        source_file = run_dir / f"{student}.safetensors"
        if not source_file.exists():
            raise FileNotFoundError(f"{source_file}: the run of recipe {name!r} did not write it")
        target_file = into / f"{shipped}.safetensors"
        atomic_write(target_file, source_file.read_bytes())
        advisor = load_actor(target_file, name=shipped)
        measured = {
            where: measure_advisor(
                advisor,
                partial(make_task, env_id),
                episodes=MEASURE_EPISODES,
                gamma=MEASURE_GAMMA,
            )
            for where, env_id in (("source", config.env_id), ("target", recipe["target"]))
        }
        meta = advisor.metadata
        entries.append(
            {
                "file": target_file.name,
                "recipe": name,
                "source_task": config.env_id,
                "target": recipe["target"],
                "algorithm": config.agent.algorithm,
                "training_steps": meta.get("training_steps"),
                "training_episodes": meta.get("extra", {}).get("episodes"),
                "evaluation_return_in_training": meta.get("measured_return"),
                "train_seconds": _train_seconds(run_dir),
                "command": f"advice-gym zoo build {name} --into advice_gym/zoo",
                "sha256": hashlib.sha256(target_file.read_bytes()).hexdigest(),
                "measured": {
                    "episodes": MEASURE_EPISODES,
                    "gamma": MEASURE_GAMMA,
                    **measured,
                },
            }
        )
    _write_manifest(into, entries)
    return entries


def _write_manifest(into: Path, entries: list[dict[str, Any]]) -> None:
    from advice_gym.files import atomic_write
    from advice_gym.zoo import read_manifest

    new = {e["file"]: e for e in entries}
    kept = [e for e in read_manifest(into) if e["file"] not in new]
    rows = sorted([*kept, *new.values()], key=lambda e: e["file"])
    text = json.dumps({"advisors": rows}, indent=2) + "\n"
    atomic_write(into / "manifest.json", text.encode())


def _fmt(value: Any) -> str:
    if value is None:
        return "-"
    if isinstance(value, float):
        return f"{value:.1f}" if abs(value) < 10 else f"{value:.0f}"
    return str(value)


def _markdown(entries: list[dict[str, Any]]) -> None:
    print(
        "| advisor | source task | target | steps | train time | source: return / discounted "
        "/ x distance / length | target: return / discounted / x distance / length |"
    )
    print("|---|---|---|---|---|---|---|")

    def cells(m: dict[str, Any]) -> str:
        return " / ".join(_fmt(m.get(k)) for k in ("return", "discounted_return", "x_distance"))

    for e in entries:
        s, t = e["measured"]["source"], e["measured"]["target"]
        minutes = "-" if e["train_seconds"] is None else f"{e['train_seconds'] / 60:.0f} min"
        print(
            f"| {Path(e['file']).stem} | {e['source_task']} | {e['target']} | "
            f"{_fmt(e['training_steps'])} | {minutes} | {cells(s)} / {_fmt(s['length'])} | "
            f"{cells(t)} / {_fmt(t['length'])} |"
        )


def _matches(name: str, pattern: str) -> bool:
    from fnmatch import fnmatchcase

    return fnmatchcase(name, pattern) if any(c in pattern for c in "*?[") else pattern in name


def _list(markdown: bool = False, patterns: list[str] | None = None) -> int:
    from advice_gym.zoo import ZOO_DIR, read_manifest

    entries = read_manifest()
    for pattern in patterns or []:
        if not any(_matches(Path(e["file"]).stem, pattern) for e in entries):
            raise ValueError(
                f"no shipped advisor matches {pattern!r}; `advice-gym zoo list` shows them all"
            )
    if patterns:
        entries = [e for e in entries if any(_matches(Path(e["file"]).stem, p) for p in patterns)]
    if markdown:
        _markdown(entries)
        return 0
    header = (
        f"{'advisor':<34} {'source task':<40} {'steps':>7} {'src ret':>8} {'tgt ret':>8} "
        f"{'tgt disc':>8} {'tgt x':>6}"
    )
    print(header)
    for e in entries:
        source, target = e["measured"]["source"], e["measured"]["target"]
        print(
            f"{Path(e['file']).stem:<34} {e['source_task']:<40} {_fmt(e['training_steps']):>7} "
            f"{_fmt(source['return']):>8} {_fmt(target['return']):>8} "
            f"{_fmt(target['discounted_return']):>8} {_fmt(target.get('x_distance')):>6}"
        )
    listed = {e["file"] for e in read_manifest()}
    unlisted = (
        []
        if patterns
        else sorted(p.name for p in ZOO_DIR.glob("*.safetensors") if p.name not in listed)
    )
    print(
        f"\n{len(entries)} of {len(listed)} advisors in {ZOO_DIR / 'manifest.json'} (returns: "
        "mean of 10 episodes)"
    )
    if unlisted:
        print(f"not in the manifest: {', '.join(unlisted)}")
    return 0


def run(args: argparse.Namespace) -> int:
    """List the manifest, or build recipes."""
    if args.action == "list":
        if args.all:
            raise ValueError("--all is for zoo build; zoo list shows every advisor by default")
        return _list(args.markdown, args.names)
    if args.markdown:
        raise ValueError("--markdown is for zoo list")
    from advice_gym.zoo import recipe_files

    if args.names and args.all:
        raise ValueError("zoo build takes recipe names or --all, not both")
    if not args.names and not args.all:
        raise ValueError(
            "zoo build needs recipe names, or --all to rebuild every advisor (hours of "
            f"training); the recipes: {', '.join(recipe_files())}"
        )
    if args.into is None:
        raise ValueError("zoo build needs --into FOLDER (advice_gym/zoo to update the shipped zoo)")
    for name in args.names or list(recipe_files()):
        for entry in build_recipe(name, args.into, args.runs, progress=not args.quiet):
            target = entry["measured"]["target"]
            print(
                f"{entry['file']}: target return {target['return']:.1f} "
                f"(discounted {target['discounted_return']:.1f})"
            )
    return 0
