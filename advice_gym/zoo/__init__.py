"""Advisors shipped with the package, trained by advice-gym's TD3 on modified source tasks.

``examples/train_advisors.py`` made them; each file's metadata names its source task, its
training steps and its measured return there.
"""

from __future__ import annotations

from importlib import resources
from pathlib import Path

from advice_gym.advisors.mlp import MLPAdvisor
from advice_gym.advisors.native import load_actor

__all__ = ["zoo_files", "load_zoo"]


def zoo_files(target: str = "Hopper") -> list[Path]:
    """The shipped advisor files whose name mentions ``target``, sorted."""
    folder = Path(str(resources.files(__package__)))
    return sorted(p for p in folder.glob("*.safetensors") if target in p.name)


def load_zoo(target: str = "Hopper") -> list[MLPAdvisor]:
    """Load the shipped advisors for ``target``, named after their files.

    Raises:
        FileNotFoundError: if none is shipped for ``target``.
    """
    files = zoo_files(target)
    if not files:
        raise FileNotFoundError(f"no advisors for {target!r} are shipped in {__package__}")
    return [load_actor(path, name=path.stem) for path in files]
