"""Advisors: the `Advisor` protocol and the built-in implementations."""

from advice_gym.advisors.base import (
    Advisor,
    CallableAdvisor,
    SeedableAdvisor,
    TorchModuleAdvisor,
    advisor_action_space,
    advisor_source_space,
    as_advisor,
)
from advice_gym.advisors.library import AdvisorLibrary
from advice_gym.advisors.mlp import ACTIVATIONS, MLPAdvisor, MLPStack
from advice_gym.advisors.native import load_actor, read_actor_metadata, save_actor
from advice_gym.advisors.random import RandomAdvisor
from advice_gym.advisors.transforms import Compose, FlattenDict, Normalize, action_rescaling

__all__ = [
    "ACTIVATIONS",
    "Advisor",
    "AdvisorLibrary",
    "CallableAdvisor",
    "Compose",
    "FlattenDict",
    "MLPAdvisor",
    "MLPStack",
    "Normalize",
    "RandomAdvisor",
    "SeedableAdvisor",
    "TorchModuleAdvisor",
    "action_rescaling",
    "advisor_action_space",
    "advisor_source_space",
    "as_advisor",
    "load_actor",
    "read_actor_metadata",
    "save_actor",
]
