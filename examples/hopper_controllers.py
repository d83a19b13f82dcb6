"""Hand-written Hopper-v5 controllers, usable as advisors.

Hopper-v5 observations (``exclude_current_positions_from_observation=True``) are
``[z, torso angle, thigh, leg, foot, vx, vz, torso ang. vel., thigh vel., leg vel., foot vel.]``
and actions are the torques of ``[thigh, leg, foot]`` in ``[-1, 1]``. None of these controllers
is good at hopping; each is good at something (standing, leaning, pushing off), which is the
situation LEA is meant for.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

from advice_gym import CallableAdvisor

JOINTS = slice(2, 5)
JOINT_VELOCITIES = slice(8, 11)


def stand(obs: NDArray[np.float64]) -> NDArray[np.float64]:
    """PD control of every joint to its zero angle, with torso-angle feedback on the thigh."""
    torques = -4.0 * obs[:, JOINTS] - 0.4 * obs[:, JOINT_VELOCITIES]
    torques[:, 0] += 3.0 * obs[:, 1] + 0.3 * obs[:, 7]
    return np.clip(torques, -1.0, 1.0)


def lean_forward(obs: NDArray[np.float64]) -> NDArray[np.float64]:
    """Hold a crouched posture that leans the torso forward (tends to fall forward, moving)."""
    target = np.array([-0.4, -0.3, 0.3])
    torques = 3.0 * (target - obs[:, JOINTS]) - 0.3 * obs[:, JOINT_VELOCITIES]
    torques[:, 0] += 2.0 * (obs[:, 1] + 0.15)
    return np.clip(torques, -1.0, 1.0)


def push_off(obs: NDArray[np.float64]) -> NDArray[np.float64]:
    """Extend the leg and foot while falling, fold them while rising: a crude hop."""
    falling = obs[:, 6:7] < 0.0
    extend = np.where(falling, 1.0, -0.6)
    torques = np.concatenate([-2.0 * obs[:, 1:2] - 0.2 * obs[:, 7:8], extend, 0.5 * extend], 1)
    return np.clip(torques, -1.0, 1.0)


def hopper_controllers() -> list[CallableAdvisor]:
    """The three controllers as advisors named ``stand``, ``lean-forward`` and ``push-off``."""
    return [
        CallableAdvisor(stand, name="stand"),
        CallableAdvisor(lean_forward, name="lean-forward"),
        CallableAdvisor(push_off, name="push-off"),
    ]
