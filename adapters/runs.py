"""What a training run needs besides its configuration: its task and its advisor library.

The command line's ``train``, the sweep runner and the sweep's checks build runs through here,
above the formats and the tasks they combine.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

from gymnasium import spaces

from adapters.formats import load_library
from advice_gym import Advisor

__all__ = ["library_for_config"]


def library_for_config(
    config: Any, extra_specs: Sequence[Any] = (), *, zoo: str | None = None
) -> list[Advisor]:
    """The advisors of a training run: ``config.advice.advisors``, then ``extra_specs``, then
    the shipped advisors for ``zoo`` (e.g. ``"td3-Hopper*"``); spaces from ``config.env_id``.

    Examples:
        >>> from advice_gym.algorithms import load_config
        >>> config = load_config(
        ...     overrides={"env_id": "Hopper-v5", "advice.advisors": [{"format": "random"}]}
        ... )
        >>> [a.name for a in library_for_config(config, zoo="td3-HopperBigFoot")]
        ['random-1', 'td3-HopperBigFoot']
    """
    from adapters.source_tasks import make_task

    probe = make_task(config.env_id, **config.env_kwargs)
    obs_space, act_space = probe.observation_space, probe.action_space
    probe.close()
    if not isinstance(obs_space, spaces.Box) or not isinstance(act_space, spaces.Box):
        raise ValueError(f"{config.env_id}: the trainer needs Box observation and action spaces")
    specs = [*config.advice.advisors, *extra_specs]
    advisors = load_library(specs, obs_space, act_space)
    if zoo:
        from advice_gym.zoo import load_zoo

        advisors += load_zoo(zoo)
    return advisors
