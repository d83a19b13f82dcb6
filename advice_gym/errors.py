"""Exceptions raised by advice-gym."""

from __future__ import annotations

from pathlib import Path

__all__ = ["AdvisorError", "AdvisorFileError", "one_line"]


class AdvisorError(RuntimeError):
    """An advisor raised, or returned a wrong shape, NaN or inf.

    Attributes:
        advisor: the failing advisor's name.
        index: its index in the library.
    """

    def __init__(self, message: str, *, advisor: str, index: int) -> None:
        super().__init__(message)
        self.advisor = advisor
        self.index = index


class AdvisorFileError(ValueError):
    """An advisor file is not in the expected format, is damaged, or does not fit the env.

    The message always names the file and the problem.

    Attributes:
        path: the file.
    """

    def __init__(self, path: str | Path, problem: str) -> None:
        self.path = Path(path)
        super().__init__(f"{self.path}: {problem}")


def one_line(exc: BaseException) -> str:
    """An exception's message on one line, whole: ``heading:`` then its items joined by ``;``.

    Examples:
        >>> one_line(ValueError("invalid configuration (overrides):\\n  seed: must be >= 0"))
        'invalid configuration (overrides): seed: must be >= 0'
    """
    text = str(exc).strip() or type(exc).__name__
    parts = [part.strip() for part in text.splitlines() if part.strip()]
    line = parts[0] if parts else ""
    for part in parts[1:]:
        line += (" " if line.endswith(":") else "; ") + part
    return line
