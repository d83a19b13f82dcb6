"""Making a target task: ``gym.make``, with dm_control's tasks registered and ``Dict``
observations flattened (numpy and gymnasium only)."""

from __future__ import annotations

import warnings
from typing import Any

import gymnasium as gym

__all__ = ["make_env"]


def make_env(env_id: str, **kwargs: Any) -> gym.Env[Any, Any]:
    """``gym.make`` with dm_control registered and ``Dict`` observations flattened.

    Examples:
        >>> make_env("dm_control/cartpole-swingup-v0").observation_space.shape  # a flattened Dict
        (5,)
    """
    if env_id.startswith("dm_control/"):
        with warnings.catch_warnings():
            # dm_control probes GLFW first; on a headless machine GLFW warns that DISPLAY is
            # unset before dm_control moves on to EGL or OSMesa. Nothing to act on.
            warnings.filterwarnings("ignore", message=".*DISPLAY environment variable")
            import shimmy

            gym.register_envs(shimmy)
            env = gym.make(env_id, **kwargs)
    else:
        env = gym.make(env_id, **kwargs)
    if isinstance(env.observation_space, gym.spaces.Dict):
        env = gym.wrappers.FlattenObservation(env)
    return env
