"""advice-gym: reinforcement learning from a library of possibly unreliable advisor policies.

The core is `GuidedEnv`, a Gymnasium wrapper that puts the advice of every advisor in
the info dict and can follow one advisor for a few steps (commitment), and the
`Advisor` protocol. It needs only numpy and gymnasium.
"""

from advice_gym.advisors import (
    Advisor,
    AdvisorLibrary,
    CallableAdvisor,
    Compose,
    FlattenDict,
    MLPAdvisor,
    Normalize,
    RandomAdvisor,
    SeedableAdvisor,
    TorchModuleAdvisor,
    as_advisor,
    load_actor,
    save_actor,
)
from advice_gym.errors import AdvisorError, AdvisorFileError
from advice_gym.guided_env import AGENT, NO_ACTION, GuidedEnv, request_commitments
from advice_gym.vector import GuidedVectorEnv

__version__ = "0.1.0"

__all__ = [
    "AGENT",
    "NO_ACTION",
    "AdvisorLibrary",
    "Advisor",
    "AdvisorError",
    "AdvisorFileError",
    "CallableAdvisor",
    "Compose",
    "FlattenDict",
    "GuidedEnv",
    "GuidedVectorEnv",
    "MLPAdvisor",
    "Normalize",
    "RandomAdvisor",
    "SeedableAdvisor",
    "TorchModuleAdvisor",
    "__version__",
    "as_advisor",
    "load_actor",
    "save_actor",
    "request_commitments",
]
