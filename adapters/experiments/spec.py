"""Sweep specs: one base configuration, a grid of conditions, and the runs they expand to."""

from __future__ import annotations

import itertools
from dataclasses import dataclass
from fnmatch import fnmatchcase
from pathlib import Path
from typing import Any

import yaml
from pydantic import BaseModel, ConfigDict, Field, ValidationError, field_validator

__all__ = ["NO_LIBRARY", "Run", "SweepSpec", "load_spec"]

NO_LIBRARY = "no-advice"
"""The library name of methods that use no advisor (DDPG/TD3): they run once per variant."""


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
        seeds: the seeds.
        last_evaluations: the final performance of a run is the mean of this many of its
            last evaluations.
        threshold: the return whose first crossing is the time to threshold (optional).
        exclude: glob patterns over ``method/library/variant``; the conditions they match are
            left out of the grid (``"rpl/two-advisors/*"``, ``"none/*/beta=1*"``).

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

    @field_validator("methods")
    @classmethod
    def _known(cls, methods: tuple[str, ...]) -> tuple[str, ...]:
        from advice_gym.algorithms.methods import METHODS

        unknown = [m for m in methods if m not in METHODS]
        if unknown:
            raise ValueError(f"unknown method(s) {unknown}; choose from {', '.join(METHODS)}")
        return methods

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
        from advice_gym.algorithms.methods import METHODS

        out: list[Run] = []
        used: set[str] = set()
        for seed, method, (variant, overrides) in itertools.product(
            self.seeds, self.methods, self.variants.items()
        ):
            entry = METHODS[method]
            advised = entry.guided or entry.prepare is not None
            libraries = self.libraries.items() if advised else [(NO_LIBRARY, ())]
            for library, advisors in libraries:
                condition = f"{method}/{library}/{variant}"
                matched = {p for p in self.exclude if fnmatchcase(condition, p)}
                if matched:
                    used |= matched
                    continue
                try:
                    entry.check_advisors(len(advisors))
                except ValueError as exc:
                    raise ValueError(
                        f"condition {condition}: {exc} (leave it out with exclude)"
                    ) from None
                folder = root / method / library / variant / f"seed{seed}"
                out.append(Run(method, library, variant, seed, folder, advisors, overrides))
        unused = [p for p in self.exclude if p not in used]
        if unused:
            raise ValueError(f"exclude pattern(s) {unused} match no condition of the grid")
        return out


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
        """The run's configuration: ``base``, then its variant, method, library and seed."""
        data: dict[str, Any] = {k: v for k, v in base.items()}
        data.update(self.overrides)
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
        problems = "; ".join(
            f"{'.'.join(str(p) for p in e['loc']) or '(top level)'}: {e['msg']}"
            for e in exc.errors()
        )
        raise ValueError(f"invalid sweep spec {path}: {problems}") from None
