"""Sweep specs: one base configuration, a grid of conditions, and the runs they expand to."""

from __future__ import annotations

import itertools
from dataclasses import dataclass
from fnmatch import fnmatchcase
from pathlib import Path
from typing import Any

import yaml
from pydantic import BaseModel, ConfigDict, Field, ValidationError, field_validator, model_validator

__all__ = [
    "CLAIM_KINDS",
    "NO_LIBRARY",
    "PREREGISTERED",
    "Claim",
    "Run",
    "SweepSpec",
    "advisor_label",
    "load_spec",
]

PREREGISTERED = ("last_evaluations", "threshold", "claims", "min_seeds")
"""The keys of a spec that state how its results are judged: fixed once results exist."""

NO_LIBRARY = "no-advice"
"""The library name of methods that use no advisor (DDPG/TD3): they run once per variant."""


CLAIM_KINDS = ("ratio", "difference", "above", "below", "near", "sooner")
"""What a pre-registered claim compares, each over seeds with a 95% bootstrap interval:
``ratio``: IQM(a) / IQM(b) > bound; ``difference``: IQM(a) - IQM(b) > bound; ``above`` and
``below``: IQM(a) > bound or < bound (a fixed level, such as an advisor's return); ``near``:
|IQM(a) / ref - 1| < tolerance, ref IQM(b) or else bound; ``sooner``: the median time to the
spec's threshold of b minus that of a > bound (steps, 0 by default)."""


class Claim(BaseModel):
    """A claim a sweep is run to test, stated before it runs.

    Attributes:
        id: a short label shared by the rows of one claim (``G1``).
        kind: one of `CLAIM_KINDS`.
        a: the condition the claim is about, ``method/library/variant``.
        b: the condition it is compared with (``ratio``, ``difference``, ``sooner``).
        bound: the value the statistic must pass (``near``: the level, when there is no b).
        tolerance: ``near``: the relative distance allowed.
        at_step: score the runs at this step (the mean of the last evaluations up to it)
            instead of at their end.
        text: what the claim says, in words (optional).

    Examples:
        >>> Claim(id="G1", kind="ratio", a="lea-v/strong/default", b="none/no-advice/default",
        ...       bound=2.0, at_step=50000).b
        'none/no-advice/default'
    """

    model_config = ConfigDict(extra="forbid", frozen=True)

    id: str
    kind: str
    a: str
    b: str | None = None
    bound: float = 0.0
    tolerance: float = Field(0.2, gt=0.0)
    at_step: int | None = Field(None, ge=1)
    text: str | None = None

    @field_validator("kind")
    @classmethod
    def _known_kind(cls, kind: str) -> str:
        if kind not in CLAIM_KINDS:
            raise ValueError(f"unknown claim kind {kind!r}; choose from {', '.join(CLAIM_KINDS)}")
        return kind

    @field_validator("a", "b")
    @classmethod
    def _condition(cls, label: str | None) -> str | None:
        if label is not None and len(label.split("/")) != 3:
            raise ValueError(f"a condition is method/library/variant, got {label!r}")
        return label

    def model_post_init(self, context: Any) -> None:
        """A comparison names both sides, a level names one."""
        level = self.kind in ("above", "below")
        if (level and self.b is not None) or (
            self.kind in ("ratio", "difference", "sooner") and self.b is None
        ):
            needs = "no b (it compares a with bound)" if level else "a and b"
            raise ValueError(f"claim {self.id}: a {self.kind!r} claim takes {needs}")


def _default_variants() -> dict[str, dict[str, Any]]:
    return {"default": {}}


class SweepSpec(BaseModel):
    """A sweep: ``methods x libraries x variants x seeds`` on ``base``.

    Attributes:
        name: the sweep's name.
        base: a training configuration (the keys of ``advice-gym train``'s YAML).
        methods: method names (keys of ``advice_gym.algorithms.METHODS``).
        libraries: advisor libraries by name, each a list of advisor specs
            (``{format, path, name, options}``); methods without advice ignore them.
        variants: named sets of dotted overrides (``{"C=1": {"advice.commitment": 1}}``).
            A method option (``advice.options.beta_a``) set in ``base`` or a variant reaches
            the methods whose options model has it, and no other; one that no method of the
            spec takes is an error.
        seeds: the seeds.
        last_evaluations: the final performance of a run is the mean of this many of its
            last evaluations.
        threshold: the return whose first crossing is the time to threshold (optional).
        exclude: glob patterns over ``method/library/variant``; the conditions they match are
            left out of the grid (``"rpl/two-advisors/*"``, ``"none/*/beta=1*"``).
        claims: the claims the sweep tests (`Claim`), stated before it runs.
        min_seeds: the seeds each side of a claim needs for a verdict; below it a claim is
            "too few seeds".

    The score (``last_evaluations``), ``threshold``, ``claims`` and ``min_seeds`` are the
    spec's pre-registration: a sweep folder records them with its first run, and a spec that
    changes them cannot run into that folder.

    Examples:
        >>> from pathlib import Path
        >>> spec = SweepSpec(
        ...     name="demo",
        ...     methods=("lea-v", "none"),
        ...     libraries={"two-random": ({"format": "random"}, {"format": "random"})},
        ...     seeds=(0, 1),
        ... )
        >>> [run.id for run in spec.runs(Path("runs/demo"))]  # doctest: +NORMALIZE_WHITESPACE
        ['lea-v/two-random/default/seed0', 'none/no-advice/default/seed0',
         'lea-v/two-random/default/seed1', 'none/no-advice/default/seed1']
    """

    model_config = ConfigDict(extra="forbid", frozen=True)

    name: str
    base: dict[str, Any] = Field(default_factory=dict)
    methods: tuple[str, ...] = Field(min_length=1)
    libraries: dict[str, tuple[dict[str, Any], ...]] = Field(default_factory=dict)
    variants: dict[str, dict[str, Any]] = Field(default_factory=_default_variants)
    seeds: tuple[int, ...] = Field(min_length=1)
    last_evaluations: int = Field(5, ge=1)
    threshold: float | None = None
    exclude: tuple[str, ...] = ()
    claims: tuple[Claim, ...] = ()
    min_seeds: int = Field(5, ge=1)

    @field_validator("methods")
    @classmethod
    def _known(cls, methods: tuple[str, ...]) -> tuple[str, ...]:
        from advice_gym.algorithms.methods import method_named

        for method in methods:
            method_named(method)
        return methods

    @model_validator(mode="after")
    def _options_taken(self) -> SweepSpec:
        settings = [("base", self.base), *(("variant " + k, v) for k, v in self.variants.items())]
        for where, overrides in settings:
            for key in _option_keys(overrides):
                if not any(key in _options_of(method) for method in self.methods):
                    raise ValueError(
                        f"{where}: advice.options.{key}: no method of this spec takes it "
                        f"({', '.join(self.methods)})"
                    )
        return self

    def runs(self, root: Path) -> list[Run]:
        """Every run of the grid, with its folder under ``root``, seed by seed.

        Every condition of the first seed comes before any run of the next seed, the baseline
        included, so that a sweep stopped partway holds complete comparisons for its first
        seeds; within a seed, conditions follow the spec's order of methods, variants and
        libraries.

        Raises:
            ValueError: an ``exclude`` pattern that matches no condition, or a condition whose
                library has a number of advisors its method does not take.
        """
        from advice_gym.algorithms.common.config import ConfigError, load_config
        from advice_gym.algorithms.methods import method_named

        out: list[Run] = []
        used: set[str] = set()
        checked: set[str] = set()
        for seed, method, (variant, overrides) in itertools.product(
            self.seeds, self.methods, self.variants.items()
        ):
            entry = method_named(method)
            libraries = self.libraries.items() if entry.uses_advisors else [(NO_LIBRARY, ())]
            for library, advisors in libraries:
                condition = f"{method}/{library}/{variant}"
                matched = {p for p in self.exclude if fnmatchcase(condition, p)}
                if matched:
                    used |= matched
                    continue
                folder = root / method / library / variant / f"seed{seed}"
                run = Run(method, library, variant, seed, folder, advisors, overrides)
                if condition not in checked:
                    checked.add(condition)
                    try:
                        advice = load_config(overrides=run.config_overrides(self.base)).advice
                    except ConfigError as exc:
                        problems = "; ".join(exc.problems)
                        raise ConfigError(
                            f"run {run.folder}: invalid configuration: {problems}"
                        ) from None
                    try:
                        entry.check(advice, [advisor_label(a) for a in advisors])
                    except ValueError as exc:
                        raise ValueError(
                            f"condition {condition}: {exc} (leave it out with exclude)"
                        ) from None
                out.append(run)
        unused = [p for p in self.exclude if p not in used]
        if unused:
            raise ValueError(f"exclude pattern(s) {unused} match no condition of the grid")
        return out


OPTIONS = "advice.options"


def _option_keys(overrides: dict[str, Any]) -> list[str]:
    """The method options that dotted overrides set (``advice.options.<key>``)."""
    keys = []
    for key, value in overrides.items():
        if key == OPTIONS and isinstance(value, dict):
            keys += list(value)
        elif key.startswith(OPTIONS + "."):
            keys.append(key.split(".")[2])
    return keys


def _options_of(method: str) -> set[str]:
    """The option names that ``method``'s options model takes."""
    from advice_gym.algorithms.methods import method_named

    model = method_named(method).options
    return set(model.model_fields) if model is not None else set()


def advisor_label(advisor: dict[str, Any]) -> str:
    """How messages name an advisor spec of a library: its name, else its path or format."""
    return str(advisor.get("name") or advisor.get("path") or advisor.get("format", "native"))


@dataclass(frozen=True)
class Run:
    """One training run of a sweep."""

    method: str
    library: str
    variant: str
    seed: int
    folder: Path
    advisors: tuple[dict[str, Any], ...]
    overrides: dict[str, Any]

    @property
    def id(self) -> str:
        """``method/library/variant/seed<N>``: the run's folder under the sweep's."""
        return f"{self.method}/{self.library}/{self.variant}/seed{self.seed}"

    @property
    def condition(self) -> tuple[str, str, str]:
        """What the seeds of a condition share: ``(method, library, variant)``."""
        return (self.method, self.library, self.variant)

    def config_overrides(self, base: dict[str, Any]) -> dict[str, Any]:
        """The run's configuration: ``base``, then its variant, method, library and seed; of
        the method options they set, those its method takes."""
        taken = _options_of(self.method)
        data: dict[str, Any] = {}
        for key, value in [*base.items(), *self.overrides.items()]:
            if key == OPTIONS and isinstance(value, dict):
                data.update({f"{OPTIONS}.{k}": v for k, v in value.items() if k in taken})
            elif not key.startswith(OPTIONS + ".") or key.split(".")[2] in taken:
                data[key] = value
        data.update(
            {
                "advice.method": self.method,
                "advice.advisors": list(self.advisors),
                "seed": self.seed,
                "out_dir": str(self.folder),
                "progress": False,
            }
        )
        return data


def load_spec(path: str | Path) -> SweepSpec:
    """Read a sweep spec from YAML.

    Raises:
        ValueError: an unreadable file, bad YAML, or a spec that does not validate, with the
            file and the key named.
    """
    path = Path(path)
    try:
        data = yaml.safe_load(path.read_text())
    except OSError as exc:
        raise ValueError(f"cannot read sweep spec {path}: {exc.strerror or exc}") from exc
    except yaml.YAMLError as exc:
        raise ValueError(f"{path} is not valid YAML: {exc}") from exc
    try:
        return SweepSpec.model_validate(data)
    except ValidationError as exc:
        from advice_gym.algorithms.common.config import validation_problems

        problems = "; ".join(validation_problems(exc))
        raise ValueError(f"invalid sweep spec {path}: {problems}") from None
