"""Advisors shipped with the package, and the manifest that says where each came from.

Each ``.safetensors`` file is a native advisor; ``manifest.json`` records, per file, its
recipe (``recipes/<name>.yaml``), source task, algorithm, training steps and time, the
command that remakes it, its SHA-256, and its measured returns (undiscounted and discounted,
on its source task and on its target, with the forward distance where the task has one).
``advice-gym zoo`` prints it; ``advice-gym zoo build NAME`` remakes an entry.
"""

from __future__ import annotations

import json
from importlib import resources
from pathlib import Path
from typing import Any

from advice_gym.advisors.mlp import MLPAdvisor
from advice_gym.advisors.native import load_actor

__all__ = ["ZOO_DIR", "load_zoo", "read_manifest", "recipe_files", "zoo_files"]

ZOO_DIR = Path(str(resources.files(__package__)))
"""The folder of the shipped advisors."""


def zoo_files(target: str = "Hopper") -> list[Path]:
    """The shipped advisor files whose name mentions ``target``, sorted."""
    return sorted(p for p in ZOO_DIR.glob("*.safetensors") if target in p.name)


def load_zoo(target: str = "Hopper") -> list[MLPAdvisor]:
    """Load the shipped advisors for ``target``, named after their files.

    Raises:
        FileNotFoundError: if none is shipped for ``target``.
    """
    files = zoo_files(target)
    if not files:
        raise FileNotFoundError(f"no advisors for {target!r} are shipped in {__package__}")
    return [load_actor(path, name=path.stem) for path in files]


def read_manifest(folder: Path = ZOO_DIR) -> list[dict[str, Any]]:
    """The manifest's entries (an empty list when there is no manifest yet).

    Example:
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
    """The recipes that make the zoo's advisors, by name."""
    return {p.stem: p for p in sorted((ZOO_DIR / "recipes").glob("*.yaml"))}
