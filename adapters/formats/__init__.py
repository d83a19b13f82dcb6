"""Advisor formats: one registry from a format's name to its loader and options.

A configuration (``advice.advisors`` in YAML) or the command line (``--advisor``) names an
advisor by format, path, name and options; `load_library` turns a list of such specs
into advisors. Each format imports its heavy library (torch, ONNX Runtime) only when a file of
that format is loaded.

* `adapters.formats.registry`: `FORMATS`, `register_format`, and the checking of options;
* one module per format (`builtin`: native, zoo, random; `sb3`, `onnx`, `torchrl`), each
  registering itself with the options it declares;
* `adapters.formats.library`: loading and naming a library; `adapters.formats.bounds`: the
  source task's action bounds.

Adding a format is one module that calls `register_format`, imported below:

    >>> from adapters.formats import FORMATS
    >>> sorted(FORMATS)
    ['native', 'onnx', 'random', 'sb3', 'torchrl', 'zoo']
"""

from __future__ import annotations

from adapters.formats import builtin, onnx, sb3, torchrl  # noqa: F401  (each registers itself)
from adapters.formats.library import load_advisor, load_library
from adapters.formats.registry import (
    FORMATS,
    AdvisorFormat,
    AdvisorSpecError,
    Option,
    register_format,
)

__all__ = [
    "FORMATS",
    "AdvisorFormat",
    "AdvisorSpecError",
    "Option",
    "load_advisor",
    "load_library",
    "register_format",
]
