"""The registered source tasks: the Henderson et al. 2017 suite on Gymnasium v5, and more.

Every task is registered under the ``advice_gym`` namespace with its historical name, e.g.
``gym.make("advice_gym/HopperGravityHalf-v0")``, and keeps its target's observation and
action spaces. The factories apply their edits when the env is built, so ``gym.make``,
``gym.make_vec`` and subprocess vector envs all get them.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import gymnasium as gym

from adapters.source_tasks.mujoco_edits import BODY_PARTS, describe

__all__ = ["NAMESPACE", "SourceTask", "SOURCE_TASKS", "make_task", "register_source_tasks"]

NAMESPACE = "advice_gym"

_GRAVITY = {"Half": 0.5, "ThreeQuarters": 0.75, "OneAndQuarter": 1.25, "OneAndHalf": 1.5}
_SIZE = {"Big": 1.25, "Small": 0.75}
_MUJOCO_ENTRY = "adapters.source_tasks.mujoco_edits:make_modified_env"
_DMC_ENTRY = "adapters.source_tasks.dm_control_edits:make_dm_control_source"


@dataclass(frozen=True)
class SourceTask:
    """A registered source task.

    Attributes:
        name: the historical name, e.g. ``"HopperGravityHalf"``.
        target: the target task whose spaces it keeps, e.g. ``"Hopper-v5"``.
        kwargs: the factory's arguments.
        entry_point: the factory.
        suite: ``"henderson2017"`` for the original suite, else ``"extra"``.
        max_episode_steps: the time limit (``None``: the task's own).
    """

    name: str
    target: str
    kwargs: dict[str, Any]
    entry_point: str = _MUJOCO_ENTRY
    suite: str = "extra"
    max_episode_steps: int | None = 1000

    @property
    def id(self) -> str:
        """The Gymnasium id."""
        return f"{NAMESPACE}/{self.name}-v0"

    @property
    def description(self) -> str:
        """What the task changes, in one line."""
        return describe(self.kwargs)


def _mujoco_tasks() -> list[SourceTask]:
    tasks: list[SourceTask] = []
    for robot, parts in BODY_PARTS.items():
        target = f"{robot}-v5"
        for label, factor in _GRAVITY.items():
            tasks.append(
                SourceTask(
                    f"{robot}Gravity{label}",
                    target,
                    {"base_id": target, "gravity": factor},
                    suite="henderson2017",
                )
            )
        for size, factor in _SIZE.items():
            for part in parts:
                tasks.append(
                    SourceTask(
                        f"{robot}{size}{part.capitalize()}",
                        target,
                        {"base_id": target, "body_scale": {part: factor}},
                        suite="henderson2017",
                    )
                )
        tasks += [
            SourceTask(
                f"{robot}Backward", target, {"base_id": target, "forward_reward_weight": -1.0}
            ),
            SourceTask(
                f"{robot}TargetVelocity",
                target,
                {"base_id": target, "reward": {"kind": "target_velocity", "target": 1.0}},
            ),
            SourceTask(
                f"{robot}CtrlCostX10",
                target,
                {"base_id": target, "ctrl_cost_weight": 1e-2 if robot != "HalfCheetah" else 1.0},
            ),
            SourceTask(f"{robot}Jump", target, {"base_id": target, "reward": {"kind": "jump"}}),
            SourceTask(
                f"{robot}HeavyTorso", target, {"base_id": target, "body_mass": {"torso": 2.0}}
            ),
            SourceTask(f"{robot}LowFriction", target, {"base_id": target, "friction": 0.5}),
            SourceTask(f"{robot}WeakActuators", target, {"base_id": target, "gear": 0.7}),
            SourceTask(f"{robot}HighDamping", target, {"base_id": target, "damping": 3.0}),
        ]
    return tasks


def _dm_control_tasks() -> list[SourceTask]:
    walker = {"domain": "walker", "task": "run"}
    finger = {"domain": "finger", "task": "turn_hard"}
    reacher = {"domain": "reacher", "task": "hard"}

    def dmc(name: str, target: str, **kwargs: Any) -> SourceTask:
        return SourceTask(name, target, kwargs, entry_point=_DMC_ENTRY, max_episode_steps=None)

    run, turn, reach = (
        "dm_control/walker-run-v0",
        "dm_control/finger-turn_hard-v0",
        ("dm_control/reacher-hard-v0"),
    )
    return [
        dmc("walker-run-GravityHalf", run, **walker, gravity=0.5),
        dmc("walker-run-GravityOneAndHalf", run, **walker, gravity=1.5),
        dmc("walker-run-HeavyTorso", run, **walker, body_mass={"torso": 2.0}),
        dmc("walker-run-BigTorso", run, **walker, geom_scale={"torso": 1.25}),
        dmc("walker-run-Backward", run, **walker, walker_direction=-1.0),
        dmc("walker-run-Walk", run, **walker, walker_speed=1.0),
        dmc("finger-turn_hard-BigFingertip", turn, **finger, geom_scale={"fingertip": 1.5}),
        dmc("finger-turn_hard-HeavySpinner", turn, **finger, body_mass={"spinner": 3.0}),
        dmc("reacher-hard-HeavyArm", reach, **reacher, body_mass={"arm": 2.0, "hand": 2.0}),
        dmc("reacher-hard-LongArm", reach, **reacher, geom_scale={"arm": 1.25}),
    ]


SOURCE_TASKS: tuple[SourceTask, ...] = tuple(_mujoco_tasks() + _dm_control_tasks())
"""Every source task, in registration order."""


def register_source_tasks() -> list[str]:
    """Register every source task with Gymnasium (idempotent); return their ids.

    Examples:
        >>> ids = register_source_tasks()
        >>> "advice_gym/HopperBigFoot-v0" in ids and register_source_tasks() == ids
        True
    """
    ids = []
    for task in SOURCE_TASKS:
        if task.id not in gym.registry:
            gym.register(
                id=task.id,
                entry_point=task.entry_point,
                kwargs=dict(task.kwargs),
                max_episode_steps=task.max_episode_steps,
            )
        ids.append(task.id)
    return ids


def make_task(env_id: str, **kwargs: Any) -> gym.Env[Any, Any]:
    """Make any task advice-gym trains on: a Gymnasium id, a ``dm_control/...`` id (its ``Dict``
    observations flattened), or a source task of `SOURCE_TASKS` (``advice_gym/...``).

    Examples:
        >>> make_task("advice_gym/HopperBigFoot-v0").action_space.shape
        (3,)
    """
    from advice_gym.envs import make_env

    register_source_tasks()
    return make_env(env_id, **kwargs)
