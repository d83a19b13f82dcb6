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
    return parser


def main(argv: Sequence[str] | None = None) -> int:
    """Run the command line; return the exit status."""
    args = build_parser().parse_args(argv)
    return int(args.handler(args))


if __name__ == "__main__":
    sys.exit(main())
