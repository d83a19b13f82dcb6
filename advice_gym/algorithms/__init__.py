"""The bundled learners: DDPG/TD3, LEA-V and LEA-P, and the training loop (needs torch)."""

from advice_gym.algorithms.common.config import (
    AdviceConfig,
    AdvisorSpec,
    AgentConfig,
    ConfigError,
    TrainConfig,
    load_config,
)
from advice_gym.algorithms.common.critic_check import CriticCheck
from advice_gym.algorithms.lea import LEAP, LEAV
from advice_gym.algorithms.methods import METHODS, Method, register_method
from advice_gym.algorithms.stacked import StackedTD3
from advice_gym.algorithms.stacked_trainer import StackedTrainer, stackable
from advice_gym.algorithms.td3 import TD3, TrainingDivergedError
from advice_gym.algorithms.trainer import Trainer, TrainResult, evaluate, make_env

__all__ = [
    "LEAP",
    "LEAV",
    "METHODS",
    "Method",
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
    "evaluate",
    "load_config",
    "make_env",
    "register_method",
    "stackable",
]
