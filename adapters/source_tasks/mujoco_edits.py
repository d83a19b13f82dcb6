"""Transition-modified Gymnasium MuJoCo tasks: gravity, masses, friction, gears, damping, geometry.

Two kinds of edit:

* **runtime edits** of the compiled ``MjModel`` (gravity, body masses, friction, actuator gear,
  joint damping), applied by the `ModelEdits` wrapper right after construction and again
  after unpickling or deep-copying (MuJoCo envs rebuild themselves from their constructor
  arguments, which would otherwise drop the edits). Mass edits are followed by
  ``mujoco.mj_setConst`` so that derived quantities are recomputed;
* **geometry edits** (bigger or smaller body parts) recompile the model from an edited XML
  through ``mujoco.MjSpec``; the edited XML is written once to a cache folder and passed as
  ``xml_file``.

`make_modified_env` combines both with the reward modifiers of
`adapters.source_tasks.rewards`; it is the entry point of every registered source task.
"""

from __future__ import annotations

import hashlib
from collections.abc import Mapping
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import gymnasium as gym
import gymnasium.envs.mujoco as gym_mujoco_envs
import mujoco
import numpy as np

from adapters.source_tasks.rewards import make_reward_wrapper
from advice_gym.files import atomic_write, user_cache_dir

__all__ = [
    "BODY_PARTS",
    "ModelEdits",
    "RuntimeEdits",
    "describe",
    "make_modified_env",
    "scale_geom",
    "scaled_model_xml",
]

#: Geoms of each named body part, per robot (left and right legs scale together).
BODY_PARTS: dict[str, dict[str, tuple[str, ...]]] = {
    "Hopper": {
        "torso": ("torso_geom",),
        "thigh": ("thigh_geom",),
        "leg": ("leg_geom",),
        "foot": ("foot_geom",),
    },
    "Walker2d": {
        "torso": ("torso_geom",),
        "thigh": ("thigh_geom", "thigh_left_geom"),
        "leg": ("leg_geom", "leg_left_geom"),
        "foot": ("foot_geom", "foot_left_geom"),
    },
    "HalfCheetah": {
        "torso": ("torso",),
        "head": ("head",),
        "thigh": ("bthigh", "fthigh"),
        "leg": ("bshin", "fshin"),
        "foot": ("bfoot", "ffoot"),
    },
}

_XML_FILES = {"Hopper": "hopper.xml", "Walker2d": "walker2d.xml", "HalfCheetah": "half_cheetah.xml"}
_TOTAL_MASS_ROBOTS = frozenset({"HalfCheetah"})
"""Robots whose XML sets ``settotalmass``: always built from a rewritten XML without it."""


@dataclass(frozen=True)
class RuntimeEdits:
    """Multiplicative edits of a compiled MuJoCo model.

    Attributes:
        gravity: factor on ``opt.gravity``.
        body_mass: factor on the mass and inertia of each named body (``"*"``: every body).
        friction: factor on the sliding friction of every geom.
        gear: factor on every actuator's gear (its strength).
        damping: factor on every joint's damping.

    Examples:
        >>> import gymnasium as gym
        >>> env = gym.make("Hopper-v5")
        >>> model = env.unwrapped.model
        >>> RuntimeEdits(gravity=0.5).apply(model, env.unwrapped.data)
        >>> float(model.opt.gravity[2])
        -4.905
        >>> RuntimeEdits(gear=-1.0)
        Traceback (most recent call last):
        ...
        ValueError: RuntimeEdits: gear must be a finite factor >= 0, got -1.0
    """

    gravity: float = 1.0
    body_mass: Mapping[str, float] = field(default_factory=dict)
    friction: float = 1.0
    gear: float = 1.0
    damping: float = 1.0

    def __post_init__(self) -> None:
        for key in ("gravity", "friction", "gear", "damping"):
            value = getattr(self, key)
            if not np.isfinite(value) or (key != "gravity" and value < 0):
                raise ValueError(f"RuntimeEdits: {key} must be a finite factor >= 0, got {value}")
        for body, factor in self.body_mass.items():
            if not np.isfinite(factor) or factor <= 0:
                raise ValueError(f"RuntimeEdits: mass factor of {body!r} must be > 0, got {factor}")

    @property
    def is_identity(self) -> bool:
        """Whether applying these edits changes nothing."""
        return (
            self.gravity == 1.0
            and self.friction == 1.0
            and self.gear == 1.0
            and self.damping == 1.0
            and all(v == 1.0 for v in self.body_mass.values())
        )

    def apply(self, model: mujoco.MjModel, data: mujoco.MjData) -> None:
        """Apply the edits to ``model`` in place (then ``mj_setConst``)."""
        model.opt.gravity[:] = model.opt.gravity * self.gravity
        model.geom_friction[:, 0] *= self.friction
        model.actuator_gear[:, 0] *= self.gear
        model.dof_damping[:] *= self.damping
        for body, factor in self.body_mass.items():
            ids = range(1, model.nbody) if body == "*" else [_body_id(model, body)]
            for i in ids:
                model.body_mass[i] *= factor
                model.body_inertia[i] *= factor
        mujoco.mj_setConst(model, data)


def _body_id(model: mujoco.MjModel, name: str) -> int:
    i = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_BODY, name)
    if i < 0:
        names = [model.body(j).name for j in range(1, model.nbody)]
        raise ValueError(f"no body named {name!r} in the model; it has {names}")
    return int(i)


class ModelEdits(gym.Wrapper[Any, Any, Any, Any]):
    """Apply `RuntimeEdits` to a MuJoCo env's model, and again after unpickling.

    Args:
        env: a Gymnasium MuJoCo env (``env.unwrapped.model``/``data``).
        edits: what to change.
    """

    def __init__(self, env: gym.Env[Any, Any], edits: RuntimeEdits) -> None:
        super().__init__(env)
        self.edits = edits
        self._apply()

    def _apply(self) -> None:
        base = self.env.unwrapped
        self.edits.apply(base.model, base.data)  # type: ignore[attr-defined]

    def __getstate__(self) -> dict[str, Any]:
        return self.__dict__.copy()

    def __setstate__(self, state: dict[str, Any]) -> None:
        # The inner MuJoCo env was rebuilt from its constructor arguments: re-apply the edits.
        self.__dict__.update(state)
        self._apply()


def scaled_model_xml(robot: str, body_scale: Mapping[str, float]) -> Path:
    """Write the robot's XML with body parts scaled to the user's cache; return its path.

    The file lives in `advice_gym.files.user_cache_dir` (``models/``), named by a hash of
    its content, and is rewritten whenever what is there differs from what this call makes.

    Hopper and Walker2d scale the capsule radius only, as in Henderson et al. 2017;
    HalfCheetah scales radius and length and keeps its masses from the volumes (its
    ``settotalmass`` is disabled).

    Args:
        robot: ``"Hopper"``, ``"Walker2d"`` or ``"HalfCheetah"``.
        body_scale: factor per body part (the keys of `BODY_PARTS` for the robot).

    Examples:
        >>> import mujoco
        >>> path = scaled_model_xml("Hopper", {"foot": 1.25})
        >>> mujoco.MjModel.from_xml_path(str(path)).nbody  # a model MuJoCo compiles
        5
    """
    if robot not in BODY_PARTS:
        raise ValueError(f"no geometry edits for {robot!r}; supported: {sorted(BODY_PARTS)}")
    parts = BODY_PARTS[robot]
    unknown = sorted(set(body_scale) - set(parts))
    if unknown:
        raise ValueError(f"{robot} has no body part(s) {unknown}; it has {sorted(parts)}")
    for part, factor in body_scale.items():
        if not np.isfinite(factor) or factor <= 0:
            raise ValueError(f"scale of {part!r} must be > 0, got {factor}")
    source = Path(gym_mujoco_envs.__file__).parent / "assets" / _XML_FILES[robot]
    spec = mujoco.MjSpec.from_file(str(source))
    if spec.compiler.settotalmass > 0:
        # MuJoCo deprecates settotalmass ("scale the masses and densities in the model"): bake
        # the scaling it applied to the unedited model into the densities, then let the edited
        # parts' masses follow their volumes (the rest of the robot is unchanged).
        total = spec.compiler.settotalmass
        spec.compiler.settotalmass = -1
        factor = total / float(spec.compile().body_subtreemass[0])
        for geom in spec.geoms:
            geom.density = geom.density * factor
    for part, factor in body_scale.items():
        for geom_name in parts[part]:
            scale_geom(spec.geom(geom_name), factor, length=robot == "HalfCheetah")
    spec.compile()
    xml = spec.to_xml()
    key = hashlib.sha256(xml.encode()).hexdigest()[:16]
    target = user_cache_dir("models") / f"{robot}-{key}.xml"
    # Reuse a cached file only when its content is exactly what this call would write.
    if not (target.is_file() and target.read_text() == xml):
        atomic_write(target, xml.encode())
    return target


def scale_geom(geom: Any, factor: float, *, length: bool = True) -> None:
    """Scale a geom of a ``mujoco.MjSpec``: its radius, and with ``length`` its extent too.

    The extent is the ``fromto`` segment (scaled about its middle) when the geom has one, else
    the remaining size components (a capsule's half-length, a box's half-sizes).
    """
    size = np.array(geom.size, dtype=float)
    size[0] *= factor
    if length:
        fromto = np.array(geom.fromto, dtype=float)
        if np.all(np.isfinite(fromto)) and np.any(fromto != 0):
            middle = (fromto[:3] + fromto[3:]) / 2
            geom.fromto = np.concatenate(
                [middle + (fromto[:3] - middle) * factor, middle + (fromto[3:] - middle) * factor]
            )
        else:
            size[1:] *= factor
    geom.size = size


def make_modified_env(
    base_id: str,
    *,
    gravity: float = 1.0,
    body_mass: Mapping[str, float] | None = None,
    friction: float = 1.0,
    gear: float = 1.0,
    damping: float = 1.0,
    body_scale: Mapping[str, float] | None = None,
    reward: Mapping[str, Any] | None = None,
    **env_kwargs: Any,
) -> gym.Env[Any, Any]:
    """Build a Gymnasium MuJoCo env with transition and reward modifications.

    The observation and action spaces are the base env's. Use it directly, or through the
    registered source tasks (`adapters.source_tasks.register_source_tasks`).

    Args:
        base_id: the target task, e.g. ``"Hopper-v5"``.
        gravity: see `RuntimeEdits`.
        body_mass: see `RuntimeEdits`.
        friction: see `RuntimeEdits`.
        gear: see `RuntimeEdits`.
        damping: see `RuntimeEdits`.
        body_scale: factor per body part, recompiled through ``MjSpec`` (see
            `scaled_model_xml`).
        reward: a reward modifier, e.g. ``{"kind": "target_velocity", "target": 1.0}``;
            see `adapters.source_tasks.rewards.make_reward_wrapper`.
        **env_kwargs: passed to the base env (e.g. ``forward_reward_weight=-1``).

    Examples:
        >>> env = make_modified_env("Hopper-v5", gravity=0.5)
        >>> float(env.unwrapped.model.opt.gravity[2])
        -4.905
    """
    spec = gym.spec(base_id)
    robot = spec.name
    edits = RuntimeEdits(
        gravity=gravity,
        body_mass=dict(body_mass or {}),
        friction=friction,
        gear=gear,
        damping=damping,
    )
    # mj_setConst on a model compiled with settotalmass draws MuJoCo's deprecation warning:
    # edited models of such robots are built from an XML with the masses baked in instead.
    if body_scale or (robot in _TOTAL_MASS_ROBOTS and not edits.is_identity):
        env_kwargs.setdefault("xml_file", str(scaled_model_xml(robot, body_scale or {})))
    creator = gym.envs.registration.load_env_creator(spec.entry_point)  # type: ignore[arg-type]
    env = creator(**{**spec.kwargs, **env_kwargs})
    if not isinstance(env, gym.Env):
        raise TypeError(f"{base_id} does not build a single gymnasium.Env")
    if not edits.is_identity:
        env = ModelEdits(env, edits)
    if reward:
        env = make_reward_wrapper(env, reward)
    return env


def describe(kwargs: Mapping[str, Any]) -> str:
    """A one-line description of a source task's modifications (for ``advice-gym tasks``)."""
    parts = []
    for key, value in kwargs.items():
        if key == "base_id":
            continue
        if isinstance(value, Mapping):
            value = ", ".join(f"{k}={v}" for k, v in value.items())
            parts.append(f"{key}({value})")
        else:
            parts.append(f"{key}={value}")
    return "; ".join(parts) or "unmodified"
