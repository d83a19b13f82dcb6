"""Training configuration: pydantic models, loadable from YAML, validated with clear messages.

Defaults follow the LEA authors' code where the paper is silent (see the docs' "Open
details" page): advice is consulted with probability 0.2 at each step where no commitment runs.

This module holds data only. Which methods exist, and what options each takes, is the method
table's business (`advice_gym.algorithms.methods.resolve` checks a configuration against it).
"""

from __future__ import annotations

import itertools
from pathlib import Path
from typing import Any, Literal

import yaml
from pydantic import (
    BaseModel,
    ConfigDict,
    Field,
    ValidationError,
    model_validator,
)

__all__ = [
    "LEARNER_PRESETS",
    "TRAINING_PRESETS",
    "AgentConfig",
    "AdviceConfig",
    "AdviceSchedule",
    "AdvisorSpec",
    "GateConfig",
    "TrainConfig",
    "ConfigError",
    "default_out_dir",
    "load_config",
    "validation_problems",
]


class _Strict(BaseModel):
    model_config = ConfigDict(extra="forbid", frozen=True)


LEARNER_PRESETS: dict[str, dict[str, Any]] = {
    "ddpg": {"n_critics": 1, "policy_delay": 1, "target_policy_noise": 0.0},
    "td3": {"n_critics": 2, "policy_delay": 2, "target_policy_noise": 0.2},
}
"""DDPG is TD3 with one critic, no policy delay and no target smoothing: ``algorithm`` names
one of these presets, and any of its keys given explicitly overrides the preset."""


class AgentConfig(_Strict):
    """The off-policy learner: TD3's update, configured as DDPG or TD3 by ``algorithm``.

    Examples:
        >>> AgentConfig(algorithm="td3").n_critics, AgentConfig().n_critics  # the presets
        (2, 1)
        >>> AgentConfig(algorithm="td3", n_critics=1).n_critics  # an explicit key wins
        1
    """

    algorithm: Literal["ddpg", "td3"] = "ddpg"
    hidden_sizes: tuple[int, ...] = Field((256, 256), min_length=1)
    gamma: float = Field(0.99, ge=0.0, le=1.0)
    tau: float = Field(0.005, gt=0.0, le=1.0)
    batch_size: int = Field(256, ge=1)
    buffer_size: int = Field(1_000_000, ge=1)
    warmup_steps: int = Field(1000, ge=0, description="uniform random actions first")
    actor_lr: float = Field(3e-4, gt=0.0)
    critic_lr: float = Field(3e-4, gt=0.0)
    exploration_noise: float = Field(0.1, ge=0.0, description="Gaussian std, fraction of range")
    epsilon: float = Field(0.0, ge=0.0, le=1.0, description="chance of a uniform random action")
    train_freq: int = Field(1, ge=1, description="environment steps between update phases")
    gradient_steps: int = Field(1, ge=1, description="updates in each update phase")
    optimizer: Literal["adam", "rmsprop"] = "adam"
    max_grad_norm: float | None = Field(None, gt=0.0, description="gradient-norm clipping")
    n_critics: int = Field(
        1, ge=1, le=16, description="critic members; 2: TD3's clipped double Q, more: an ensemble"
    )
    target_critics: int | None = Field(
        None,
        ge=1,
        description="the Bellman target's minimum is over this many members drawn at random "
        "at each update (IBRL: 2 of 5); None: over all of them (TD3)",
    )
    critic_layer_norm: bool = Field(False, description="LayerNorm after each hidden layer")
    actor_q: Literal["first", "min"] = Field(
        "first",
        description="the actor ascends Q_1 (DDPG, TD3) or the minimum over the members (IBRL)",
    )
    policy_delay: int = Field(1, ge=1, description="critic updates per actor update")
    target_policy_noise: float = Field(0.0, ge=0.0, description="TD3's target smoothing std")
    target_noise_clip: float = Field(0.5, ge=0.0, description="clip of that noise")
    acting: Literal["torch", "numpy"] = Field(
        "torch",
        description="numpy: act and score eq. 5's candidates for one state with numpy products "
        "over the networks' weights (CPU only; cheaper, rounding differently from torch)",
    )

    @model_validator(mode="before")
    @classmethod
    def _apply_preset(cls, data: Any) -> Any:
        if not isinstance(data, dict):
            return data
        preset = LEARNER_PRESETS.get(str(data.get("algorithm", "ddpg")), {})
        return {**preset, **data}

    @model_validator(mode="after")
    def _sizes_positive(self) -> AgentConfig:
        if any(h < 1 for h in self.hidden_sizes):
            raise ValueError(f"hidden_sizes must be positive, got {list(self.hidden_sizes)}")
        if self.target_critics is not None and self.target_critics > self.n_critics:
            raise ValueError(
                f"target_critics ({self.target_critics}) is more than n_critics ({self.n_critics})"
            )
        return self


class AdvisorSpec(_Strict):
    """An advisor of the library: a file of a registered format, or a path-less one.

    The format and its options are checked when the library is loaded
    (`adapters.formats.load_library`, which lists the formats and their options).
    """

    format: str = "native"
    path: Path | None = None
    name: str | None = None
    options: dict[str, Any] = Field(default_factory=dict)


class GateConfig(_Strict):
    """The gate on whole advisors (`advice_gym.algorithms.gate`): an advisor whose recent
    segments earned less than the student's own, beyond their intervals, is no longer offered.

    Examples:
        >>> GateConfig().window, GateConfig().probe
        (50, 0.1)
    """

    window: int = Field(50, ge=2, description="segments each actor's worth is measured over")
    min_segments: int = Field(10, ge=2, description="segments each side needs before gating")
    z: float = Field(1.96, gt=0.0, description="standard errors of each side's interval")
    probe: float = Field(
        0.1,
        ge=0.0,
        le=1.0,
        description="chance a closed advisor is still offered at a consultation",
    )


class AdviceConfig(_Strict):
    """How advice is used: the method, its advisors, and the method's own options.

    ``method`` and ``options`` are checked against the method table, not here:
    `advice_gym.algorithms.methods.resolve` names an unknown method or option.
    """

    method: str = Field("lea-v", description="a key of advice_gym.algorithms.METHODS")
    advisors: tuple[AdvisorSpec, ...] = ()
    random_advisor: bool = True
    commitment: int = Field(5, ge=1, description="C: steps an advisor is followed (sec. 3.8)")
    reuse_prob: float = Field(0.2, ge=0.0, le=1.0, description="chance to consult advice")
    commitment_schedule: tuple[tuple[int, int], ...] = Field(
        (),
        description="[[step, C], ...]: from each step on, C is that value (before the first "
        "step: commitment)",
    )
    reuse_schedule: tuple[tuple[int, float], ...] = Field(
        (),
        description="[[step, p], ...]: from each step on, reuse_prob is that value (before the "
        "first step: reuse_prob)",
    )
    gate: GateConfig | None = Field(
        None, description="gate whole advisors by their measured worth (methods that select advice)"
    )
    options: dict[str, Any] = Field(
        default_factory=dict,
        description="the method's own options, checked by its entry (e.g. lea-p's beta_a)",
    )

    @model_validator(mode="after")
    def _schedules(self) -> AdviceConfig:
        for name, points, low, high in (
            ("commitment_schedule", self.commitment_schedule, 1, None),
            ("reuse_schedule", self.reuse_schedule, 0.0, 1.0),
        ):
            steps = [step for step, _ in points]
            if any(b <= a for a, b in itertools.pairwise(steps)) or min(steps, default=0) < 0:
                raise ValueError(f"{name}: the steps must be >= 0 and increasing, got {steps}")
            values = [value for _, value in points]
            if any(v < low or (high is not None and v > high) for v in values):
                bounds = f"between {low} and {high}" if high is not None else f"at least {low}"
                raise ValueError(f"{name}: every value must be {bounds}, got {values}")
        return self

    def next_change(self, step: int) -> int | None:
        """The first step after ``step`` at which a schedule changes a value, if any."""
        later = [s for s, _ in (*self.commitment_schedule, *self.reuse_schedule) if s > step]
        return min(later, default=None)

    def at(self, step: int) -> AdviceConfig:
        """The configuration in force at environment step ``step``: ``commitment`` and
        ``reuse_prob`` as their schedules set them then (itself when it has none).

        Examples:
            >>> advice = AdviceConfig(reuse_schedule=((0, 1.0), (20_000, 0.2)),
            ...                       commitment_schedule=((50_000, 1),))
            >>> [(a.reuse_prob, a.commitment) for a in map(advice.at, (0, 19_999, 20_000, 60_000))]
            [(1.0, 5), (1.0, 5), (0.2, 5), (0.2, 1)]
        """
        if not self.commitment_schedule and not self.reuse_schedule:
            return self
        commitment = next(
            (c for s, c in reversed(self.commitment_schedule) if s <= step), self.commitment
        )
        reuse = next((p for s, p in reversed(self.reuse_schedule) if s <= step), self.reuse_prob)
        return self.model_copy(update={"commitment": commitment, "reuse_prob": reuse})


class AdviceSchedule:
    """`AdviceConfig.at` for a run that asks at every step: the configuration in force is
    computed again only at a step where a schedule changes a value.

    Examples:
        >>> schedule = AdviceSchedule(AdviceConfig(reuse_schedule=((0, 1.0), (100, 0.2))))
        >>> [schedule.at(step).reuse_prob for step in (0, 99, 100, 5_000)]
        [1.0, 1.0, 0.2, 0.2]
    """

    def __init__(self, advice: AdviceConfig) -> None:
        self.advice = advice
        self._span: tuple[int, int | None] = (-1, 0)  # the steps where _now holds: none yet
        self._now = advice

    def at(self, step: int) -> AdviceConfig:
        """The configuration in force at ``step``."""
        start, until = self._span
        if not (start <= step and (until is None or step < until)):
            self._now = self.advice.at(step)
            self._span = (step, self.advice.next_change(step))
        return self._now


TRAINING_PRESETS: dict[str, dict[str, Any]] = {
    "modern": {
        "agent": {
            "optimizer": "adam",
            "actor_lr": 3e-4,
            "critic_lr": 3e-4,
            "max_grad_norm": None,
            "exploration_noise": 0.1,
            "epsilon": 0.0,
            "train_freq": 1,
            "gradient_steps": 1,
            "warmup_steps": 1000,
        },
        "advice": {"random_advisor": True},
        "eval_every": 5000,
        "eval_episodes": 10,
    },
    "authors": {
        "agent": {
            "optimizer": "rmsprop",
            "actor_lr": 1e-3,
            "critic_lr": 1e-3,
            "max_grad_norm": 0.5,
            "exploration_noise": 0.2,
            "epsilon": 0.2,
            "train_freq": 10_000,
            "gradient_steps": 1000,
            "warmup_steps": 1000,
        },
        "advice": {"random_advisor": False},
        "eval_every": 10_000,
        "eval_episodes": 10,
    },
}
"""Training regimes, the same for every method: ``modern`` (today's DDPG/TD3 defaults: Adam
3e-4, one update per step, noise 0.1) and ``authors`` (the LEA authors' code: RMSprop 1e-3
clipped at 0.5, noise 0.2 and epsilon 0.2 on every method, 1,000 updates after every 10,000
steps, no random advisor). Keys given explicitly override the preset's."""


def default_out_dir(data: dict[str, Any]) -> Path:
    """``runs/<env>-<method>-seed<N>``: a run's folder when its configuration names none.

    Examples:
        >>> default_out_dir({"env_id": "dm_control/walker-run-v0", "seed": 3})
        PosixPath('runs/dm_control-walker-run-v0-lea-v-seed3')
    """
    env_id = str(data.get("env_id", TrainConfig.model_fields["env_id"].default))
    given = data.get("advice")
    advice: dict[str, Any] = given if isinstance(given, dict) else {}
    method = str(advice.get("method", AdviceConfig.model_fields["method"].default))
    seed = data.get("seed", 0)
    return Path("runs") / f"{env_id.replace('/', '-')}-{method}-seed{seed}"


def _merged(preset: dict[str, Any], data: dict[str, Any]) -> dict[str, Any]:
    out = dict(preset)
    for key, value in data.items():
        if isinstance(value, dict) and isinstance(out.get(key), dict):
            out[key] = _merged(out[key], value)
        else:
            out[key] = value
    return out


class TrainConfig(_Strict):
    """A training run.

    Examples:
        >>> config = TrainConfig(preset="authors")
        >>> config.agent.optimizer, config.agent.train_freq, config.agent.gradient_steps
        ('rmsprop', 10000, 1000)
    """

    preset: Literal["modern", "authors"] = Field(
        "modern", description="the training regime the other keys start from"
    )
    env_id: str = "Hopper-v5"
    env_kwargs: dict[str, Any] = Field(default_factory=dict)
    total_steps: int = Field(100_000, ge=1)
    seed: int = Field(0, ge=0)
    agent: AgentConfig = AgentConfig()
    advice: AdviceConfig = AdviceConfig()
    eval_every: int = Field(5000, ge=1)
    eval_episodes: int = Field(10, ge=1)
    checkpoint_every: int = Field(10_000, ge=1)
    max_episodes: int | None = Field(
        None, ge=1, description="stop after this many episodes, if before total_steps"
    )
    snapshot_episodes: tuple[int, ...] = Field(
        (), description="save the student after these episodes (student_episode<N>.safetensors)"
    )
    snapshot_steps: tuple[int, ...] = Field(
        (), description="save the student after these steps (student_step<N>.safetensors)"
    )
    out_dir: Path = Field(
        Path("runs/default"),
        description="the run's folder; when not given, runs/<env>-<method>-seed<N>",
    )
    threads: int = Field(1, ge=1)
    device: str = "cpu"
    progress: bool = True
    tensorboard: bool = True

    @model_validator(mode="before")
    @classmethod
    def _apply_preset(cls, data: Any) -> Any:
        if not isinstance(data, dict):
            return data
        preset = TRAINING_PRESETS.get(str(data.get("preset", "modern")))
        data = data if preset is None else _merged(preset, data)
        if data.get("out_dir") is None:
            data = {**data, "out_dir": default_out_dir(data)}
        return data

    @model_validator(mode="after")
    def _consistent(self) -> TrainConfig:
        if self.agent.batch_size > self.agent.buffer_size:
            raise ValueError(
                f"agent.batch_size ({self.agent.batch_size}) is larger than agent.buffer_size "
                f"({self.agent.buffer_size})"
            )
        return self


class ConfigError(ValueError):
    """A configuration file or value that cannot be used; the message says where and why.

    Attributes:
        problems: one ``dotted.key: message`` per problem (the message's lines after its
            heading).
    """

    def __init__(self, message: str, problems: list[str] | None = None) -> None:
        super().__init__(message)
        self.problems = problems if problems is not None else [message]


MOVED_KEYS: dict[str, str] = {
    "advice.beta_a": "advice.options.beta_a (lea-p)",
    "advice.selection_critic": "advice.options.selection_critic (lea-v, lea-p)",
    "advice.finetune_from": "advice.options.advisor (finetune)",
}
"""Keys of earlier versions and where they live now, for the message that rejects them."""


def validation_problems(error: ValidationError, prefix: str = "") -> list[str]:
    """One ``dotted.key: message (got value)`` per problem, in this project's words.

    pydantic's own wording is left out: its ``Value error,`` prefixes, "Extra inputs are not
    permitted" (here: "unknown key") and "(top level)". ``prefix`` is put before each key.

    Examples:
        >>> try:
        ...     TrainConfig.model_validate({"total_stepz": 5, "advice": {"commitment": 0}})
        ... except ValidationError as error:
        ...     for problem in validation_problems(error):
        ...         print(problem)
        advice.commitment: must be greater than or equal to 1 (got 0)
        total_stepz: unknown key
    """
    problems = []
    for item in error.errors():
        where = prefix + ".".join(str(p) for p in item["loc"])
        message = str(item["msg"])
        for pydantic_prefix in ("Value error, ", "Assertion failed, "):
            message = message.removeprefix(pydantic_prefix)
        message = message.replace("Input should be ", "must be ")
        got = item.get("input")
        if item["type"] == "extra_forbidden":
            moved = MOVED_KEYS.get(where.removeprefix(prefix))
            message = "unknown key" + (f"; it is now {moved}" if moved else "")
        elif "input" in item and not isinstance(got, dict):
            message += f" (got {got!r})"
        problems.append(f"{where}: {message}" if where else message)
    return problems


def _explain(error: ValidationError, source: str) -> str:
    problems = validation_problems(error)
    return "\n".join([f"invalid configuration ({source}):", *(f"  {p}" for p in problems)])


def load_config(
    path: str | Path | None = None, overrides: dict[str, Any] | None = None
) -> TrainConfig:
    """Build a `TrainConfig` from a YAML file and/or dotted overrides.

    Args:
        path: a YAML file (keys as in `TrainConfig`), or ``None`` for the defaults.
        overrides: ``{"agent.batch_size": 64, "total_steps": 5000}``; applied after the file.

    Raises:
        ConfigError: an unreadable file, bad YAML, unknown keys, wrong types or impossible
            values, each named by its dotted key.

    Examples:
        >>> load_config(overrides={"advice.commitment": 3}).advice.commitment
        3
        >>> load_config(overrides={"advice.commitment": 0})
        Traceback (most recent call last):
        ...
        advice_gym.algorithms.common.config.ConfigError: invalid configuration (overrides):
          advice.commitment: must be greater than or equal to 1 (got 0)
    """
    data: dict[str, Any] = {}
    source = "overrides"
    if path is not None:
        source = str(path)
        try:
            loaded = yaml.safe_load(Path(path).read_text())
        except OSError as exc:
            raise ConfigError(f"cannot read configuration {path}: {exc.strerror or exc}") from exc
        except yaml.YAMLError as exc:
            raise ConfigError(f"{path} is not valid YAML: {exc}") from exc
        if loaded is not None and not isinstance(loaded, dict):
            raise ConfigError(
                f"{path}: expected a mapping at the top level, got {type(loaded).__name__}"
            )
        data = loaded or {}
    for dotted, value in (overrides or {}).items():
        node = data
        *parents, leaf = dotted.split(".")
        for key in parents:
            node = node.setdefault(key, {})
            if not isinstance(node, dict):
                raise ConfigError(f"override {dotted!r}: {key!r} is not a section")
        node[leaf] = value
    try:
        return TrainConfig.model_validate(data)
    except ValidationError as exc:
        raise ConfigError(_explain(exc, source), validation_problems(exc)) from None
