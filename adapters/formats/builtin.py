"""The formats that need no extra: advice-gym's own files, the shipped zoo, the random advisor."""

from __future__ import annotations

from pathlib import Path
from typing import Any

from gymnasium import spaces

from adapters.formats.registry import AdvisorFormat, AdvisorSpecError, register_format
from advice_gym import Advisor, RandomAdvisor, load_actor

__all__: list[str] = []


def _native(path: Path, **kwargs: Any) -> Advisor:
    return load_actor(path, **kwargs)


def _zoo_file(entry: Path) -> Path:
    from advice_gym.zoo import ZOO_DIR

    path = ZOO_DIR / f"{entry.name}.safetensors"
    if not path.exists():
        shipped = ", ".join(sorted(p.stem for p in ZOO_DIR.glob("*.safetensors")))
        raise AdvisorSpecError(f"advisor {entry}: the zoo has no such advisor (it has {shipped})")
    return path


def _random(path: None, *, name: str, action_space: spaces.Box, **_: Any) -> Advisor:
    return RandomAdvisor(action_space, name=name)


register_format(
    AdvisorFormat("native", _native, "advice-gym's safetensors actor files (numpy only)")
)
register_format(
    AdvisorFormat(
        "zoo",
        _native,
        "a shipped advisor, by name (see advice-gym zoo list): path: td3-Walker2dBigFoot",
        resolve=_zoo_file,
    )
)
register_format(
    AdvisorFormat(
        "random",
        _random,
        "uniform random actions (no file); the paper's random advisor",
        needs_path=False,
    )
)
