"""Whether a run folder's checkpoint may be resumed with a configuration: the keys that
define a run against those that only present it."""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path
from typing import Any

import pydantic

from advice_gym.algorithms.common.config import TrainConfig
from advice_gym.algorithms.methods import canonical_dump, read_config

__all__ = [
    "ConfigMismatchError",
    "PRESENTATION_KEYS",
    "check_not_shorter",
    "check_resumable",
    "config_differences",
    "run_defining",
]


PRESENTATION_KEYS = frozenset({"out_dir", "progress", "tensorboard"})
"""Configuration keys that do not change what a run computes (a resume may change them)."""


def run_defining(config: dict[str, Any]) -> dict[str, Any]:
    """A dumped configuration without the keys of `PRESENTATION_KEYS`."""
    return {k: v for k, v in config.items() if k not in PRESENTATION_KEYS}


def _flat(data: Any, prefix: str = "") -> dict[str, Any]:
    if not isinstance(data, dict):
        return {prefix: data}
    out: dict[str, Any] = {}
    for key, value in data.items():
        out.update(_flat(value, f"{prefix}{key}." if isinstance(value, dict) else prefix + key))
    return out


def config_differences(before: dict[str, Any], after: dict[str, Any]) -> list[str]:
    """The dotted keys whose values differ between two dumped configurations, the keys of
    `PRESENTATION_KEYS` aside.

    Examples:
        >>> config_differences({"seed": 0, "agent": {"tau": 0.005}, "out_dir": "a"},
        ...                    {"seed": 0, "agent": {"tau": 0.01}, "out_dir": "b"})
        ['agent.tau']
    """
    old = {k: v for k, v in _flat(before).items() if k.split(".")[0] not in PRESENTATION_KEYS}
    new = {k: v for k, v in _flat(after).items() if k.split(".")[0] not in PRESENTATION_KEYS}
    return sorted(k for k in old.keys() | new.keys() if old.get(k) != new.get(k))


class ConfigMismatchError(ValueError):
    """A run folder's checkpoint was written with another configuration; the message names
    each differing key with both values."""

    def __init__(
        self, checkpoint: Path, keys: Sequence[str], written: dict[str, Any], now: TrainConfig
    ) -> None:
        old, new = _flat(written), _flat(canonical_dump(now))
        shown = ", ".join(f"{k} ({old.get(k)!r} there, {new.get(k)!r} now)" for k in keys[:4])
        more = f" and {len(keys) - 4} more" if len(keys) > 4 else ""
        super().__init__(
            f"{checkpoint} was written by a run with another configuration: {shown}{more}; "
            "start it over with --restart (restart=True), or give another --out (out_dir)"
        )
        self.keys = list(keys)


def check_resumable(
    written: dict[str, Any], config: TrainConfig, checkpoint: Path, step: int
) -> None:
    """Raise unless a checkpoint written at ``step`` with the dumped configuration
    ``written`` may go on as a run of ``config``: the keys that define the run agree, but
    ``total_steps``, which may grow (or shrink, while the run is unfinished).

    Raises:
        ConfigMismatchError: the keys that differ, with both values.
        ValueError: ``written`` is a configuration this version cannot read.
    """
    try:  # a key added since the checkpoint was written takes its default, as it had then
        before = canonical_dump(read_config(written))
    except pydantic.ValidationError as error:
        first = error.errors()[0]
        where = ".".join(str(part) for part in first["loc"])
        raise ValueError(
            f"{checkpoint} holds a configuration this version cannot read "
            f"({where}: {first['msg']}); use another out_dir or delete it"
        ) from None
    differing = config_differences(before, canonical_dump(config))
    if "total_steps" in differing and config.total_steps >= step:
        differing.remove("total_steps")  # a longer (or shorter, unfinished) run goes on alike
    if differing:
        raise ConfigMismatchError(checkpoint, differing, before, config)


def check_not_shorter(done: dict[str, Any] | None, config: TrainConfig, folder: Path) -> None:
    """Raise when ``folder``'s done record ``done`` is of a run finished at more steps than
    ``config.total_steps``: a shorter run cannot be cut from it.

    Examples:
        >>> config = TrainConfig(total_steps=1000)
        >>> check_not_shorter({"total_steps": 1000}, config, Path("run"))  # the same run
        >>> check_not_shorter({"total_steps": 5000}, config, Path("run"))  # doctest: +ELLIPSIS
        Traceback (most recent call last):
        ...
        ValueError: run holds a run finished at 5000 steps; a run of 1000 steps cannot be ...
    """
    if done is not None and int(done["total_steps"]) > config.total_steps:
        raise ValueError(
            f"{folder} holds a run finished at {done['total_steps']} steps; a run of "
            f"{config.total_steps} steps cannot be cut from it: start it over with --restart "
            "(restart=True), or give another --out (out_dir)"
        )
