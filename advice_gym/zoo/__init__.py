"""Advisors shipped with the package, and the manifest that says where each came from.

Each ``.safetensors`` file is a native advisor; ``manifest.json`` records, per file, its
recipe (``recipes/<name>.yaml``), source task, algorithm, training steps and time, the
command that remakes it, its SHA-256, and its measured returns (undiscounted and discounted,
on its source task and on its target, with the forward distance where the task has one).
``advice-gym zoo`` prints it; ``advice-gym zoo build NAME`` remakes an entry.
"""

from __future__ import annotations

import json
from fnmatch import fnmatch
from importlib import resources
from pathlib import Path
from typing import Any

from advice_gym.advisors.mlp import MLPAdvisor
from advice_gym.advisors.native import load_actor

__all__ = ["ZOO_DIR", "load_zoo", "read_manifest", "recipe_files", "zoo_files"]

ZOO_DIR = Path(str(resources.files(__package__)))
"""The folder of the shipped advisors."""


def zoo_files(select: str = "td3-Hopper*") -> list[Path]:
    """The shipped advisor files, sorted: those whose name matches ``select`` (a glob pattern
    over the file stems, e.g. ``"td3-Walker2d*"`` or ``"ddpg-Hopper-strong"``), or whose name
    contains it when it has no ``*``.

    Examples:
        >>> [p.stem for p in zoo_files("td3-Walker2dBig*")]
        ['td3-Walker2dBigFoot']
    """
    files = ZOO_DIR.glob("*.safetensors")
    if "*" in select or "?" in select:
        return sorted(p for p in files if fnmatch(p.stem, select))
    return sorted(p for p in files if select in p.name)


def load_zoo(select: str = "td3-Hopper*") -> list[MLPAdvisor]:
    """Load the shipped advisors that `zoo_files` selects, named after their files.

    Raises:
        FileNotFoundError: if none matches.

    Examples:
        >>> import numpy as np
        >>> [advisor.name for advisor in load_zoo("ddpg-Hopper-[mws]*")]
        ['ddpg-Hopper-medium', 'ddpg-Hopper-strong', 'ddpg-Hopper-weak']
        >>> load_zoo("td3-HopperBigFoot")[0](np.zeros((2, 11))).shape
        (2, 3)
    """
    files = zoo_files(select)
    if not files:
        shipped = ", ".join(p.stem for p in sorted(ZOO_DIR.glob("*.safetensors")))
        raise FileNotFoundError(f"no shipped advisor matches {select!r}; the zoo has {shipped}")
    return [load_actor(path, name=path.stem) for path in files]


def read_manifest(folder: Path = ZOO_DIR) -> list[dict[str, Any]]:
    """The manifest's entries (an empty list when there is no manifest yet).

    Examples:
        >>> entries = read_manifest()
        >>> all({"file", "source_task", "target", "sha256", "command"} <= set(e) for e in entries)
        True
    """
    path = folder / "manifest.json"
    if not path.exists():
        return []
    data = json.loads(path.read_text())
    return list(data["advisors"])


def recipe_files() -> dict[str, Path]:
    """The recipes that make the zoo's advisors, by name.

    Examples:
        >>> recipe_files()["td3-HopperBigFoot"].name
        'td3-HopperBigFoot.yaml'
    """
    return {p.stem: p for p in sorted((ZOO_DIR / "recipes").glob("*.yaml"))}
