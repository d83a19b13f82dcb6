"""What every ``--help`` of the command shares: the defaults shown beside each option."""

from __future__ import annotations

import argparse

__all__ = ["HelpFormatter"]


class HelpFormatter(argparse.ArgumentDefaultsHelpFormatter):
    """argparse's defaults formatter, silent where the default is ``None`` or ``False``
    (an option whose default the help text states itself, or a plain switch)."""

    def _get_help_string(self, action: argparse.Action) -> str:
        text = action.help or ""
        if action.default in (None, False, argparse.SUPPRESS) or "(default:" in text:
            return text
        return super()._get_help_string(action) or text
