"""The bundled learners: DDPG/TD3, LEA-V and LEA-P, the other methods, and the training loop.

The learners need torch; the configuration (`advice_gym.algorithms.common.config`) does not,
so the names below are imported when first used: reading and validating a configuration
imports no torch.
"""

from __future__ import annotations

import importlib
from typing import TYPE_CHECKING, Any

if TYPE_CHECKING:
    from advice_gym.algorithms.common.config import (
        AdviceConfig,
        AdvisorSpec,
        AgentConfig,
        ConfigError,
        TrainConfig,
        load_config,
    )
    from advice_gym.algorithms.critic_check import CriticCheck
    from advice_gym.algorithms.evaluation import evaluate
    from advice_gym.algorithms.lea import LEAP, LEAV
    from advice_gym.algorithms.methods import METHODS, Method, register_method
    from advice_gym.algorithms.selection_check import SelectionCheck, check_selection
    from advice_gym.algorithms.stacked import StackedTD3
    from advice_gym.algorithms.stacked_trainer import StackedTrainer, stackable
    from advice_gym.algorithms.td3 import TD3, TrainingDivergedError
    from advice_gym.algorithms.trainer import Trainer, TrainResult
    from advice_gym.envs import make_env

_WHERE = {
    "AdviceConfig": "advice_gym.algorithms.common.config",
    "AdvisorSpec": "advice_gym.algorithms.common.config",
    "AgentConfig": "advice_gym.algorithms.common.config",
    "ConfigError": "advice_gym.algorithms.common.config",
    "TrainConfig": "advice_gym.algorithms.common.config",
    "load_config": "advice_gym.algorithms.common.config",
    "CriticCheck": "advice_gym.algorithms.critic_check",
    "LEAP": "advice_gym.algorithms.lea",
    "LEAV": "advice_gym.algorithms.lea",
    "METHODS": "advice_gym.algorithms.methods",
    "Method": "advice_gym.algorithms.methods",
    "register_method": "advice_gym.algorithms.methods",
    "SelectionCheck": "advice_gym.algorithms.selection_check",
    "check_selection": "advice_gym.algorithms.selection_check",
    "StackedTD3": "advice_gym.algorithms.stacked",
    "StackedTrainer": "advice_gym.algorithms.stacked_trainer",
    "stackable": "advice_gym.algorithms.stacked_trainer",
    "TD3": "advice_gym.algorithms.td3",
    "TrainingDivergedError": "advice_gym.algorithms.td3",
    "Trainer": "advice_gym.algorithms.trainer",
    "TrainResult": "advice_gym.algorithms.trainer",
    "evaluate": "advice_gym.algorithms.evaluation",
    "make_env": "advice_gym.envs",
}

__all__ = [
    "LEAP",
    "LEAV",
    "METHODS",
    "Method",
    "SelectionCheck",
    "StackedTD3",
    "StackedTrainer",
    "TD3",
    "AdviceConfig",
    "AdvisorSpec",
    "AgentConfig",
    "ConfigError",
    "CriticCheck",
    "TrainConfig",
    "TrainResult",
    "Trainer",
    "TrainingDivergedError",
    "check_selection",
    "evaluate",
    "load_config",
    "make_env",
    "register_method",
    "stackable",
]


def __getattr__(name: str) -> Any:
    module = _WHERE.get(name)
    if module is None:
        raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
    value = getattr(importlib.import_module(module), name)
    globals()[name] = value
    return value


def __dir__() -> list[str]:
    return sorted(__all__)
