"""Benchmark tables and run records name the CPU by its model, not just its architecture."""

from __future__ import annotations

import os
import platform

from adapters.experiments.machine import describe_machine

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


def test_the_line_names_the_first_processor_with_its_model_number(tmp_path):
    cpuinfo = tmp_path / "cpuinfo"
    cpuinfo.write_text(TWO_PROCESSORS)
    assert describe_machine(cpuinfo) == (
        f"Intel(R) Xeon(R) CPU @ 2.00GHz, model 85, {os.cpu_count()} cores"
    )


def test_without_a_processor_table_the_platform_names_the_processor(tmp_path):
    expected = platform.processor() or platform.machine()
    assert describe_machine(tmp_path / "absent") == f"{expected}, {os.cpu_count()} cores"
