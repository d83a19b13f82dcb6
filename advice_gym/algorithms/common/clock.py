"""The seconds a run has trained: wall and CPU time, over every sitting of a resumed run."""

from __future__ import annotations

import time

__all__ = ["RunClock"]


class RunClock:
    """Wall and CPU seconds spent training one run, the earlier sittings of a resumed run
    included.

    The CPU time is the process's; a process that trains several seeds at once (a stack)
    charges each seed its share, so that summing the seeds of a sweep counts each CPU second
    once.

    Examples:
        >>> clock = RunClock()
        >>> clock.restore(wall_s=120.0, cpu_s=100.0)  # what an earlier sitting took
        >>> clock.start_sitting(sharing=2)
        >>> clock.wall_s >= 120.0 and clock.cpu_s >= 100.0
        True
    """

    def __init__(self) -> None:
        self.wall_before = 0.0  # wall seconds of the earlier sittings
        self.cpu_before = 0.0  # and their CPU seconds
        self.start_sitting()

    def start_sitting(self, sharing: int = 1) -> None:
        """Start counting this sitting, whose process trains ``sharing`` runs at once."""
        if sharing < 1:
            raise ValueError(f"sharing must be at least 1, got {sharing}")
        self._wall_start = time.perf_counter()
        self._cpu_start = time.process_time()
        self._sharing = sharing

    def restore(self, *, wall_s: float, cpu_s: float) -> None:
        """Continue from the seconds an earlier sitting recorded."""
        self.wall_before, self.cpu_before = float(wall_s), float(cpu_s)

    @property
    def wall_s(self) -> float:
        """Wall seconds spent training, over all sittings."""
        return self.wall_before + time.perf_counter() - self._wall_start

    @property
    def cpu_s(self) -> float:
        """CPU seconds spent training, over all sittings (a stack's, divided by its runs)."""
        return self.cpu_before + (time.process_time() - self._cpu_start) / self._sharing
