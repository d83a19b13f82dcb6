"""``advice-gym train``: one training run, from a YAML configuration and flags."""

from __future__ import annotations

import argparse
from functools import partial
from typing import Any

__all__ = ["add_parser", "run"]


def add_parser(commands: Any) -> argparse.ArgumentParser:
    """Add the ``train`` command to ``commands`` (an argparse subparsers object)."""
    from adapters.cli.help import HelpFormatter
    from adapters.formats import FORMATS
    from advice_gym.algorithms.common.config import TRAINING_PRESETS, TrainConfig
    from advice_gym.algorithms.methods import METHODS

    fields = TrainConfig.model_fields
    parser: argparse.ArgumentParser = commands.add_parser(
        "train",
        help="train with one of the methods (" + ", ".join(METHODS) + ")",
        description="Train a student on a target task, with or without advice. Flags override "
        "--config, which overrides the defaults shown.",
        formatter_class=HelpFormatter,
    )
    parser.add_argument("--config", type=str, help="a YAML configuration file")
    parser.add_argument(
        "--set",
        action="append",
        metavar="KEY=VALUE",
        help="override a configuration value, e.g. --set agent.batch_size=128",
    )
    parser.add_argument(
        "--preset",
        choices=list(TRAINING_PRESETS),
        help="the training regime: modern (TD3/DDPG defaults of today: Adam 3e-4, one update "
        "per step, noise 0.1) or authors (the LEA authors' code: RMSprop 1e-3, 1,000 updates "
        f"after every 10,000 steps, noise 0.2, epsilon 0.2) (default: {fields['preset'].default})",
    )
    parser.add_argument(
        "--env-id",
        help="the target task: any Gymnasium id, dm_control/..., or advice_gym/... "
        f"(default: {fields['env_id'].default})",
    )
    parser.add_argument(
        "--method",
        choices=list(METHODS),
        help="; ".join(f"{m.name}: {m.description}" for m in METHODS.values())
        + " (default: lea-v)",
    )
    parser.add_argument(
        "--steps",
        type=int,
        help=f"total environment steps (default: {fields['total_steps'].default})",
    )
    parser.add_argument("--seed", type=int, help=f"(default: {fields['seed'].default})")
    parser.add_argument(
        "--out",
        help="output folder (default: runs/<env>-<method>-seed<N>, such as "
        "runs/Hopper-v5-lea-v-seed0)",
    )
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
    parser.add_argument(
        "--restart", action="store_true", help="start over, ignoring the folder's earlier run"
    )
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
        ("preset", "preset"),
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
    """Train (or resume, continue, or find the run complete), then print where outputs went."""
    from adapters.cli.advisor_argument import parse_advisor_argument
    from adapters.runs import library_for_config
    from adapters.source_tasks import make_task
    from advice_gym.algorithms import Trainer, load_config
    from advice_gym.algorithms.methods import resolve

    config = load_config(args.config, _overrides(args))
    resolve(config.advice)  # an unknown method or option, before any advisor loads
    extra = [parse_advisor_argument(text) for text in args.advisor or []]
    advisors = library_for_config(config, extra, zoo=args.zoo)
    trainer = Trainer(
        config, advisors, env_factory=partial(make_task, config.env_id, **config.env_kwargs)
    )
    result = trainer.run(resume=not args.restart, announce=lambda line: print(line, flush=True))
    if result.already_complete:
        print(
            f"already complete: nothing to train (--steps more than {result.steps} continues "
            "it, --restart starts it over)"
        )
    print(f"final evaluation return: {result.final_return:.1f} after {result.steps} steps")
    print(f"metrics:    {result.metrics_csv}")
    print(f"config:     {result.out_dir / 'config.yaml'}")
    print(f"checkpoint: {result.checkpoint}")
    if result.student is not None:
        print(f"student:    {result.student} (load with advice_gym.load_actor)")
    else:
        print("student:    in the checkpoint (its policy needs its advisors)")
    if config.tensorboard:
        print(f"tensorboard: tensorboard --logdir {result.out_dir / 'tensorboard'}")
    print(f"report:     advice-gym report {result.out_dir}")
    return 0
