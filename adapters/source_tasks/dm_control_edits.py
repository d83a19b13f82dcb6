"""Modified dm_control source tasks (walker, finger, reacher), as Gymnasium envs through shimmy.

* gravity and body-mass edits of the compiled physics (followed by ``mj_setConst``);
* morphology rebuilds: the domain's XML edited through ``mujoco.MjSpec`` (geom sizes scaled)
  and the physics rebuilt with the domain's own ``Physics.from_xml_string``;
* walker's speed and direction: the planar walker's reward with another target speed, or
  for running backward.

The result has the target task's observation and action spaces (flattened in Gymnasium's
alphabetical key order by default, as ``FlattenObservation`` does on
``dm_control/<domain>-<task>-v0``).
"""

from __future__ import annotations

import importlib
from collections.abc import Mapping
from typing import Any

import gymnasium as gym
import mujoco
import numpy as np

from adapters._optional import require
from adapters.source_tasks.mujoco_edits import scale_geom

__all__ = ["make_dm_control_source", "DOMAINS"]

DOMAINS = ("walker", "finger", "reacher")


def _directional_walker(move_speed: float, direction: float, random: Any) -> Any:
    """A PlanarWalker whose move reward counts velocity along ``direction`` (+1 or -1)."""
    from dm_control.suite import walker
    from dm_control.utils import rewards

    class DirectionalWalker(walker.PlanarWalker):
        def get_reward(self, physics: Any) -> float:
            standing = rewards.tolerance(
                physics.torso_height(),
                bounds=(walker._STAND_HEIGHT, float("inf")),
                margin=walker._STAND_HEIGHT / 2,
            )
            upright = (1 + physics.torso_upright()) / 2
            stand_reward = (3 * standing + upright) / 4
            move_reward = rewards.tolerance(
                direction * physics.horizontal_velocity(),
                bounds=(self._move_speed, float("inf")),
                margin=self._move_speed / 2,
                value_at_margin=0.5,
                sigmoid="linear",
            )
            return float(stand_reward * (5 * move_reward + 1) / 6)

    return DirectionalWalker(move_speed=move_speed, random=random)


def make_dm_control_source(
    domain: str,
    task: str,
    *,
    gravity: float = 1.0,
    body_mass: Mapping[str, float] | None = None,
    geom_scale: Mapping[str, float] | None = None,
    walker_speed: float | None = None,
    walker_direction: float = 1.0,
    flatten: bool = True,
    seed: int | None = None,
) -> gym.Env[Any, Any]:
    """Build a modified dm_control task as a Gymnasium env.

    Args:
        domain: ``"walker"``, ``"finger"`` or ``"reacher"``.
        task: the suite task, e.g. ``"run"``, ``"turn_hard"``, ``"easy"``.
        gravity: factor on gravity.
        body_mass: factor on the mass and inertia of named bodies.
        geom_scale: factor on the size of named geoms (morphology rebuild).
        walker_speed: walker only: the target speed of the move reward (run: 8, walk: 1).
        walker_direction: walker only: +1 forward, -1 backward.
        flatten: flatten the ``Dict`` observation (alphabetical key order).
        seed: the task's random seed (``reset(seed=...)`` re-seeds it too).

    Examples:
        >>> env = make_dm_control_source("walker", "run", gravity=0.5)
        >>> env.observation_space.shape, env.action_space.shape
        ((24,), (6,))
    """
    require("dm_control", "dmc", "dm_control source tasks")
    shimmy = require("shimmy", "dmc", "dm_control source tasks")
    from dm_control import suite
    from dm_control.rl import control

    if domain not in DOMAINS:
        raise ValueError(f"unsupported dm_control domain {domain!r}; supported: {DOMAINS}")
    if domain != "walker" and (walker_speed is not None or walker_direction != 1.0):
        raise ValueError("walker_speed / walker_direction apply to the walker domain only")
    if walker_direction not in (1.0, -1.0):
        raise ValueError(f"walker_direction must be +1 or -1, got {walker_direction}")
    base = suite.load(domain, task, task_kwargs={"random": seed})
    module = importlib.import_module(f"dm_control.suite.{domain}")
    physics = base.physics
    if geom_scale:
        xml, assets = module.get_model_and_assets()
        include = {key.removeprefix("./"): value for key, value in assets.items()}
        spec = mujoco.MjSpec.from_string(
            xml.decode() if isinstance(xml, bytes) else xml, include=include
        )
        for name, factor in geom_scale.items():
            try:
                geom = spec.geom(name)
            except (KeyError, ValueError):
                geom = None
            if geom is None:
                raise ValueError(f"{domain} has no geom named {name!r}")
            if not np.isfinite(factor) or factor <= 0:
                raise ValueError(f"scale of geom {name!r} must be > 0, got {factor}")
            scale_geom(geom, factor)
        physics = module.Physics.from_xml_string(spec.to_xml(), assets)
    task_object = base.task
    if domain == "walker" and (walker_speed is not None or walker_direction != 1.0):
        speed = walker_speed if walker_speed is not None else base.task._move_speed
        if speed <= 0:
            raise ValueError(f"walker_speed must be > 0, got {speed}")
        task_object = _directional_walker(speed, walker_direction, seed)
    model = physics.model.ptr
    if gravity != 1.0 and model.opt.disableflags & mujoco.mjtDisableBit.mjDSBL_GRAVITY:
        raise ValueError(f"the {domain} model disables gravity: a gravity edit changes nothing")
    model.opt.gravity[:] = model.opt.gravity * gravity
    for body, factor in (body_mass or {}).items():
        i = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_BODY, body)
        if i < 0:
            raise ValueError(f"{domain} has no body named {body!r}")
        if not np.isfinite(factor) or factor <= 0:
            raise ValueError(f"mass factor of {body!r} must be > 0, got {factor}")
        model.body_mass[i] *= factor
        model.body_inertia[i] *= factor
    mujoco.mj_setConst(model, physics.data.ptr)
    env = control.Environment(
        physics,
        task_object,
        time_limit=base._step_limit * base.control_timestep(),
        control_timestep=base.control_timestep(),
    )
    gym_env: gym.Env[Any, Any] = shimmy.DmControlCompatibilityV0(env)
    if flatten:
        gym_env = gym.wrappers.FlattenObservation(gym_env)
    return gym_env
