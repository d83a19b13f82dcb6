"""``advice-gym train``: one training run, from a YAML configuration and flags."""

from __future__ import annotations

import argparse
from functools import partial
from typing import Any

__all__ = ["add_parser", "run"]


def add_parser(commands: Any) -> argparse.ArgumentParser:
    """Add the ``train`` command to ``commands`` (an argparse subparsers object)."""
    from adapters.formats import FORMATS
    from advice_gym.algorithms.methods import METHODS

    parser: argparse.ArgumentParser = commands.add_parser(
        "train",
        help="train with one of the methods (" + ", ".join(METHODS) + ")",
        description="Train a student on a target task, with or without advice.",
    )
    parser.add_argument("--config", type=str, help="a YAML configuration file")
    parser.add_argument(
        "--set",
        action="append",
        metavar="KEY=VALUE",
        help="override a configuration value, e.g. --set agent.batch_size=128",
    )
    parser.add_argument(
        "--env-id", help="the target task: any Gymnasium id, dm_control/..., or advice_gym/..."
    )
    parser.add_argument(
        "--method",
        choices=list(METHODS),
        help="; ".join(f"{m.name}: {m.description}" for m in METHODS.values()),
    )
    parser.add_argument("--steps", type=int, help="total environment steps")
    parser.add_argument("--seed", type=int)
    parser.add_argument("--out", help="output folder")
    parser.add_argument(
        "--advisor",
        action="append",
        metavar="PATH[:FORMAT][,KEY=VALUE...]",
        help=(
            "an advisor: a file of format "
            + ", ".join(f for f, spec in FORMATS.items() if spec.needs_path)
            + " (default native), or 'random'; options and name= after commas, e.g. "
            "policy.onnx:onnx,squashed=true,name=expert"
        ),
    )
    parser.add_argument(
        "--zoo",
        metavar="PATTERN",
        help="add the shipped advisors matching PATTERN, e.g. 'td3-Hopper*' (see advice-gym zoo)",
    )
    parser.add_argument("--restart", action="store_true", help="ignore an existing checkpoint")
    parser.add_argument("--quiet", action="store_true", help="no progress bar")
    return parser


def _overrides(args: argparse.Namespace) -> dict[str, object]:
    import yaml

    from advice_gym.algorithms import ConfigError

    overrides: dict[str, object] = {}
    for item in args.set or []:
        if "=" not in item:
            raise ConfigError(f"--set expects KEY=VALUE, got {item!r}")
        key, value = item.split("=", 1)
        overrides[key.strip()] = yaml.safe_load(value)
    for flag, key in (
        ("env_id", "env_id"),
        ("method", "advice.method"),
        ("steps", "total_steps"),
        ("seed", "seed"),
        ("out", "out_dir"),
    ):
        if getattr(args, flag) is not None:
            overrides[key] = getattr(args, flag)
    if args.quiet:
        overrides["progress"] = False
    return overrides


def run(args: argparse.Namespace) -> int:
    """Train, then print where the outputs went."""
    from adapters.formats import library_for_config, parse_advisor_argument
    from adapters.source_tasks import make_task
    from advice_gym.algorithms import Trainer, load_config

    config = load_config(args.config, _overrides(args))
    extra = [parse_advisor_argument(text) for text in args.advisor or []]
    advisors = library_for_config(config, extra, zoo=args.zoo)
    trainer = Trainer(
        config, advisors, env_factory=partial(make_task, config.env_id, **config.env_kwargs)
    )
    result = trainer.run(resume=not args.restart)
    print(f"final evaluation return: {result.final_return:.1f} after {result.steps} steps")
    print(f"metrics:    {result.metrics_csv}")
    print(f"checkpoint: {result.checkpoint}")
    if result.student is not None:
        print(f"student:    {result.student} (load with advice_gym.load_actor)")
    else:
        print("student:    in the checkpoint (its policy needs its advisors)")
    if config.tensorboard:
        print(f"tensorboard: tensorboard --logdir {result.out_dir / 'tensorboard'}")
    return 0
