"""Load any advisor file named in a configuration, by format."""

from __future__ import annotations

from gymnasium import spaces

from advice_gym import Advisor, load_actor
from advice_gym.algorithms.common.config import AdvisorSpec

__all__ = ["load_advisor"]


def load_advisor(
    spec: AdvisorSpec, observation_space: spaces.Box, action_space: spaces.Box
) -> Advisor:
    """Load the advisor a :class:`~advice_gym.algorithms.AdvisorSpec` names.

    ``native`` files are advice-gym actors; ``sb3`` zips go through the secure SB3 loader;
    ``onnx`` graphs through ONNX Runtime; ``torchrl`` state dicts are read as TanhNormal
    actors.
    """
    obs, act = observation_space, action_space
    if spec.format == "native":
        return load_actor(spec.path, name=spec.name, observation_space=obs, action_space=act)
    if spec.format == "sb3":
        from adapters.sb3 import load_sb3_advisor

        return load_sb3_advisor(spec.path, name=spec.name, observation_space=obs, action_space=act)
    if spec.format == "onnx":
        from adapters.onnx import OnnxAdvisor

        return OnnxAdvisor(spec.path, name=spec.name, observation_space=obs, action_space=act)
    from adapters.torchrl import load_torchrl_advisor

    return load_torchrl_advisor(spec.path, name=spec.name, observation_space=obs, action_space=act)
