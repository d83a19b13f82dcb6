"""The ``advice-gym`` command line: one module per command, one place for user errors.

Every user error (a bad configuration, advisor spec or file, an unknown env id, a missing
extra) ends with one line on stderr and exit status 2; ``--debug`` shows the traceback instead.
"""

from __future__ import annotations

import argparse
import os
import sys
from collections.abc import Iterator, Sequence
from contextlib import contextmanager

from adapters.cli import report, sweep, tasks, train, zoo
from advice_gym.errors import one_line

__all__ = ["build_parser", "main", "one_line_errors", "user_errors"]

COMMANDS = (tasks, train, zoo, sweep, report)
"""The command modules; each has ``add_parser(subparsers)`` and ``run(args) -> int``."""


def user_errors() -> tuple[type[BaseException], ...]:
    """The exception types that mean bad input rather than a bug."""
    import gymnasium

    from adapters.formats import AdvisorSpecError
    from advice_gym.errors import AdvisorError, AdvisorFileError

    errors: list[type[BaseException]] = [
        AdvisorSpecError,
        AdvisorFileError,
        AdvisorError,
        gymnasium.error.Error,
        ImportError,
        OSError,
        ValueError,
    ]
    return tuple(errors)


@contextmanager
def one_line_errors(prog: str) -> Iterator[None]:
    """End a script on a user error as the command line does: one line, exit status 2.

    For the scripts beside the command line (``experiments/*.py``): inside the block, an
    exception of `user_errors` prints ``<prog>: error: <message>`` on stderr and exits with 2.

    Examples:
        >>> import contextlib, io
        >>> stderr = io.StringIO()
        >>> with contextlib.redirect_stderr(stderr):
        ...     try:
        ...         with one_line_errors("check"):
        ...             raise ValueError("runs/x: the run has no gate")
        ...     except SystemExit as exit:
        ...         print(exit.code)
        2
        >>> stderr.getvalue()
        'check: error: runs/x: the run has no gate\\n'
    """
    try:
        yield
    except user_errors() as exc:
        print(f"{prog}: error: {one_line(exc)}", file=sys.stderr)
        raise SystemExit(2) from None


def build_parser() -> argparse.ArgumentParser:
    """The argument parser of ``advice-gym``.

    Examples:
        >>> args = build_parser().parse_args(["train", "--method", "lea-p", "--steps", "5000"])
        >>> args.method, args.steps
        ('lea-p', 5000)
    """
    from adapters.cli.help import HelpFormatter, OneLineParser

    parser = OneLineParser(
        prog="advice-gym",
        description="Reinforcement learning from unreliable advice.",
        formatter_class=HelpFormatter,
    )
    parser.add_argument("--version", action="version", version=f"%(prog)s {_version()}")
    parser.add_argument("--debug", action="store_true", help="show tracebacks of errors")
    commands = parser.add_subparsers(dest="command", required=True)
    for command in COMMANDS:
        sub = command.add_parser(commands)
        sub.add_argument(
            "--debug", action="store_true", default=argparse.SUPPRESS, help="show tracebacks"
        )
        sub.set_defaults(handler=command.run)
    return parser


def _version() -> str:
    from importlib.metadata import PackageNotFoundError, version

    try:
        return version("advice-gym")
    except PackageNotFoundError:  # pragma: no cover - a source tree that is not installed
        return "(not installed)"


def main(argv: Sequence[str] | None = None) -> int:
    """Run the command line; return the exit status (2 for a user error)."""
    args = build_parser().parse_args(argv)
    if args.debug:
        return int(args.handler(args))
    try:
        return int(args.handler(args))
    except BrokenPipeError:  # the reader went away (e.g. `advice-gym zoo | head`)
        sys.stdout = open(os.devnull, "w")  # noqa: SIM115
        return 0
    except KeyboardInterrupt as exc:  # a training run says what it kept
        print(f"advice-gym: {str(exc) or 'interrupted'}", file=sys.stderr)
        return 130
    except user_errors() as exc:
        print(f"advice-gym: error: {one_line(exc)}", file=sys.stderr)
        return 2


if __name__ == "__main__":
    sys.exit(main())
