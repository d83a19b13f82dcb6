"""``advice-gym tasks``: list the registered source tasks."""

from __future__ import annotations

import argparse
from typing import Any

__all__ = ["add_parser", "run"]


def add_parser(commands: Any) -> argparse.ArgumentParser:
    """Add the ``tasks`` command to ``commands`` (an argparse subparsers object)."""
    from adapters.cli.help import HelpFormatter

    parser: argparse.ArgumentParser = commands.add_parser(
        "tasks", help="list the registered source tasks", formatter_class=HelpFormatter
    )
    parser.add_argument("--target", help="only tasks whose target contains this, e.g. Hopper")
    parser.add_argument(
        "--suite",
        choices=["henderson2017", "extra"],
        help="only the original suite, or only the extra tasks",
    )
    return parser


def run(args: argparse.Namespace) -> int:
    """Print the table of source tasks."""
    from adapters.source_tasks import SOURCE_TASKS

    rows = [t for t in SOURCE_TASKS if args.suite in (None, t.suite)]
    if args.target:
        rows = [t for t in rows if args.target.lower() in t.target.lower()]
    width = max((len(t.id) for t in rows), default=10)
    print(f"{'id':<{width}}  {'target':<32}  {'suite':<13}  changes")
    for task in rows:
        print(f"{task.id:<{width}}  {task.target:<32}  {task.suite:<13}  {task.description}")
    print(f"\n{len(rows)} source tasks (any command's --env-id takes them; in Python,")
    print("gym.make(id) after `import adapters.source_tasks`)")
    return 0
