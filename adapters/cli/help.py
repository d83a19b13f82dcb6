"""What every command of the command line shares: the defaults shown beside each option in
``--help``, and one line for a mistyped argument."""

from __future__ import annotations

import argparse
from typing import NoReturn

__all__ = ["HelpFormatter", "OneLineParser"]


class HelpFormatter(argparse.ArgumentDefaultsHelpFormatter):
    """argparse's defaults formatter, silent where the default is ``None`` or ``False``
    (an option whose default the help text states itself, or a plain switch)."""

    def _get_help_string(self, action: argparse.Action) -> str:
        text = action.help or ""
        if action.default in (None, False, argparse.SUPPRESS) or "(default:" in text:
            return text
        return super()._get_help_string(action) or text


class OneLineParser(argparse.ArgumentParser):
    """argparse's parser, whose errors are one line (the usage stays in ``--help``).

    Subcommands' parsers take this class from the parser that makes them.

    >>> parser = OneLineParser(prog="advice-gym sweep")
    >>> _ = parser.add_argument("--jobs", type=int)
    >>> parser.parse_args(["--jobs", "x"])
    Traceback (most recent call last):
    SystemExit: 2
    """

    def error(self, message: str) -> NoReturn:
        """Print ``message`` as one line on stderr, with where the help is; exit with 2."""
        self.exit(2, f"{self.prog}: error: {message} (see {self.prog} --help)\n")
