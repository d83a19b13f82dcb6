"""Checks before a sweep runs anything: every run's configuration, task and advisor library.

`check_runs` builds and validates each run's full configuration, makes each task once, and
loads each advisor library once, so that a typo in a spec's ``base``, an unknown env id or a
missing advisor file stops the sweep before its first run, named with the run's folder and
the dotted key, instead of failing every run one after the other.
"""

from __future__ import annotations

import json
from collections.abc import Sequence
from typing import Any

from adapters.sweeps.spec import Run, SweepSpec

__all__ = ["SweepCheckError", "check_runs"]


class SweepCheckError(ValueError):
    """A run of a sweep that cannot start; the message names its folder and the cause."""


def check_runs(spec: SweepSpec, runs: Sequence[Run]) -> None:
    """Validate every run of ``spec`` before any of them trains.

    Raises:
        SweepCheckError: the first run that cannot start, with its folder and the dotted key,
            env id or advisor file at fault.
    """
    from adapters.runs import library_for_config
    from adapters.source_tasks import make_task
    from advice_gym.algorithms import ConfigError, load_config
    from advice_gym.algorithms.methods import resolve
    from advice_gym.errors import one_line

    tasks: dict[str, str | None] = {}
    libraries: dict[str, list[Any] | str] = {}
    for run in runs:
        try:
            config = load_config(overrides=run.config_overrides(spec.base))
        except ConfigError as exc:
            problems = "; ".join(exc.problems)
            raise SweepCheckError(f"run {run.folder}: invalid configuration: {problems}") from None
        task = json.dumps([config.env_id, config.env_kwargs], sort_keys=True, default=str)
        if task not in tasks:
            try:
                make_task(config.env_id, **config.env_kwargs).close()
                tasks[task] = None
            except Exception as exc:  # a task that cannot be made, whatever raised
                tasks[task] = f"env_id {config.env_id!r}: {one_line(exc)}"
        if tasks[task] is not None:
            raise SweepCheckError(f"run {run.folder}: {tasks[task]}")
        library = json.dumps([task, run.advisors], sort_keys=True, default=str)
        if library not in libraries:
            try:
                libraries[library] = library_for_config(config)
            except Exception as exc:  # a file missing, damaged or of the wrong shape
                libraries[library] = f"library {run.library!r}: {one_line(exc)}"
        loaded = libraries[library]
        if isinstance(loaded, str):
            raise SweepCheckError(f"run {run.folder}: {loaded}")
        try:
            resolve(config.advice).check(config.advice, loaded)
        except ValueError as exc:
            raise SweepCheckError(f"run {run.folder}: {one_line(exc)}") from None
