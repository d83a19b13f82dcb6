"""Exceptions raised by advice-gym."""

from __future__ import annotations

from pathlib import Path

__all__ = ["AdvisorError", "AdvisorFileError"]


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
