"""Exceptions raised by advice-gym."""

from __future__ import annotations

__all__ = ["AdvisorError"]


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
