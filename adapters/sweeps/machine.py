"""The machine a measurement ran on, in one line, for benchmark tables and run records.

``platform.processor()`` is empty on Linux and ``platform.machine()`` says only ``x86_64``;
two virtual machines that both call themselves "Intel(R) Xeon(R) Processor" can differ 2x in
speed, so the line names the CPU with its model number.
"""

from __future__ import annotations

import os
import platform
from pathlib import Path

__all__ = ["describe_machine"]


def describe_machine(cpuinfo: Path = Path("/proc/cpuinfo")) -> str:
    """The CPU's name and model number (from ``cpuinfo`` where it exists) and the core count.

    Args:
        cpuinfo: Linux's processor table; elsewhere it is absent and ``platform`` names the
            processor instead.

    Returns:
        A line such as ``"Intel(R) Xeon(R) CPU @ 2.00GHz, model 85, 2 cores"``.

    Example:
        >>> from adapters.sweeps.machine import describe_machine
        >>> describe_machine().endswith(f", {os.cpu_count()} cores")
        True
    """
    first: dict[str, str] = {}
    try:
        table = cpuinfo.read_text()
    except OSError:  # not Linux
        table = ""
    for line in table.splitlines():
        key, _, value = line.partition(":")
        first.setdefault(key.strip(), value.strip())  # the first processor's fields
    name = first.get("model name") or platform.processor() or platform.machine()
    model = f", model {first['model']}" if "model" in first else ""
    return f"{name}{model}, {os.cpu_count()} cores"
