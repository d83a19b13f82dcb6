"""The ``advice-gym`` command line."""

from __future__ import annotations

import argparse
import sys
from collections.abc import Sequence

__all__ = ["main"]


def _tasks(args: argparse.Namespace) -> int:
    from adapters.source_tasks import SOURCE_TASKS

    rows = [t for t in SOURCE_TASKS if args.suite in (None, t.suite)]
    if args.target:
        rows = [t for t in rows if args.target.lower() in t.target.lower()]
    width = max((len(t.id) for t in rows), default=10)
    print(f"{'id':<{width}}  {'target':<32}  {'suite':<13}  changes")
    for task in rows:
        print(f"{task.id:<{width}}  {task.target:<32}  {task.suite:<13}  {task.description}")
    print(f"\n{len(rows)} source tasks (gym.make(id) after `import adapters.source_tasks`)")
    return 0


def _parse_value(text: str) -> object:
    import yaml

    return yaml.safe_load(text)


def _train(args: argparse.Namespace) -> int:
    from gymnasium.spaces import Box

    from adapters.loading import load_advisor
    from advice_gym.algorithms import ConfigError, Trainer, load_config, make_env
    from advice_gym.algorithms.common.config import AdvisorSpec

    overrides: dict[str, object] = {}
    for item in args.set or []:
        if "=" not in item:
            print(f"--set expects key=value, got {item!r}", file=sys.stderr)
            return 2
        key, value = item.split("=", 1)
        overrides[key.strip()] = _parse_value(value)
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
    try:
        config = load_config(args.config, overrides)
    except ConfigError as exc:
        print(exc, file=sys.stderr)
        return 2
    specs = list(config.advice.advisors)
    for text in args.advisor or []:
        path, _, fmt = text.partition(":")
        specs.append(AdvisorSpec(path=path, format=fmt or "native"))
    probe = make_env(config.env_id, **config.env_kwargs)
    obs_space, act_space = probe.observation_space, probe.action_space
    if not isinstance(obs_space, Box) or not isinstance(act_space, Box):
        print(f"{config.env_id}: the trainer needs Box spaces", file=sys.stderr)
        return 2
    advisors = [load_advisor(s, obs_space, act_space) for s in specs]
    if args.zoo:
        from advice_gym.zoo import load_zoo

        advisors += load_zoo(args.zoo)
    result = Trainer(config, advisors).run(resume=not args.restart)
    print(f"final evaluation return: {result.final_return:.1f} after {result.steps} steps")
    print(f"metrics:    {result.metrics_csv}")
    print(f"checkpoint: {result.checkpoint}")
    print(f"student:    {result.student} (load with advice_gym.load_actor)")
    if config.tensorboard:
        print(f"tensorboard: tensorboard --logdir {result.out_dir / 'tensorboard'}")
    return 0


def build_parser() -> argparse.ArgumentParser:
    """The argument parser of ``advice-gym``."""
    parser = argparse.ArgumentParser(
        prog="advice-gym", description="Reinforcement learning from unreliable advice."
    )
    commands = parser.add_subparsers(dest="command", required=True)
    tasks = commands.add_parser("tasks", help="list the registered source tasks")
    tasks.add_argument("--target", help="only tasks whose target contains this, e.g. Hopper")
    tasks.add_argument(
        "--suite",
        choices=["henderson2017", "extra"],
        help="only the original suite, or only the extra tasks",
    )
    tasks.set_defaults(handler=_tasks)

    train = commands.add_parser("train", help="train DDPG/TD3, LEA-V, LEA-P or fine-tuning")
    train.add_argument("--config", type=str, help="a YAML configuration file")
    train.add_argument(
        "--set",
        action="append",
        metavar="KEY=VALUE",
        help="override a configuration value, e.g. --set agent.batch_size=128",
    )
    train.add_argument("--env-id", help="the target task")
    train.add_argument("--method", choices=["none", "lea-v", "lea-p", "finetune"])
    train.add_argument("--steps", type=int, help="total environment steps")
    train.add_argument("--seed", type=int)
    train.add_argument("--out", help="output folder")
    train.add_argument(
        "--advisor",
        action="append",
        metavar="PATH[:FORMAT]",
        help="an advisor file (format native, sb3, onnx or torchrl)",
    )
    train.add_argument("--zoo", metavar="TARGET", help="add the shipped advisors, e.g. Hopper")
    train.add_argument("--restart", action="store_true", help="ignore an existing checkpoint")
    train.add_argument("--quiet", action="store_true", help="no progress bar")
    train.set_defaults(handler=_train)
    return parser


def main(argv: Sequence[str] | None = None) -> int:
    """Run the command line; return the exit status."""
    args = build_parser().parse_args(argv)
    return int(args.handler(args))


if __name__ == "__main__":
    sys.exit(main())
