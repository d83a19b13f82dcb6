"""Source tasks: reward- and transition-modified versions of the target tasks.

Importing this package registers every task of `SOURCE_TASKS` with Gymnasium, under
the ``advice_gym`` namespace (``gym.register_envs(adapters.source_tasks)`` makes the import
explicit for linters)::

    import gymnasium as gym
    import adapters.source_tasks

    env = gym.make("advice_gym/Walker2dBigFoot-v0")
"""

from adapters.source_tasks.mujoco_edits import (
    BODY_PARTS,
    ModelEdits,
    RuntimeEdits,
    make_modified_env,
    scaled_model_xml,
)
from adapters.source_tasks.registry import (
    NAMESPACE,
    SOURCE_TASKS,
    SourceTask,
    make_task,
    register_source_tasks,
)
from adapters.source_tasks.rewards import JumpReward, TargetVelocityReward, make_reward_wrapper

register_source_tasks()

__all__ = [
    "BODY_PARTS",
    "NAMESPACE",
    "SOURCE_TASKS",
    "JumpReward",
    "ModelEdits",
    "RuntimeEdits",
    "SourceTask",
    "TargetVelocityReward",
    "make_modified_env",
    "make_task",
    "make_reward_wrapper",
    "register_source_tasks",
    "scaled_model_xml",
]
