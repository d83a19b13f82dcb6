"""Benchmark tables and run records name the CPU by its model, not just its architecture."""

from __future__ import annotations

import os
import platform

from adapters.sweeps.machine import describe_machine

TWO_PROCESSORS = """processor\t: 0
vendor_id\t: GenuineIntel
cpu family\t: 6
model\t\t: 85
model name\t: Intel(R) Xeon(R) CPU @ 2.00GHz
flags\t\t: fpu vme avx512f

processor\t: 1
vendor_id\t: GenuineIntel
model\t\t: 85
model name\t: Intel(R) Xeon(R) CPU @ 2.00GHz
"""


def test_the_line_names_the_first_processor_with_its_model_number(tmp_path, monkeypatch):
    cpuinfo = tmp_path / "cpuinfo"
    cpuinfo.write_text(TWO_PROCESSORS)
    monkeypatch.setattr(os, "cpu_count", lambda: 6)
    assert describe_machine(cpuinfo) == "Intel(R) Xeon(R) CPU @ 2.00GHz, model 85, 6 cores"


def test_without_a_processor_table_the_platform_names_the_processor(tmp_path, monkeypatch):
    monkeypatch.setattr(os, "cpu_count", lambda: 3)
    monkeypatch.setattr(platform, "processor", lambda: "")
    monkeypatch.setattr(platform, "machine", lambda: "riscv64")
    assert describe_machine(tmp_path / "absent") == "riscv64, 3 cores"
    monkeypatch.setattr(platform, "processor", lambda: "Apple M2")
    assert describe_machine(tmp_path / "absent") == "Apple M2, 3 cores"
