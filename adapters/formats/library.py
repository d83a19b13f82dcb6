"""Loading an advisor library: each spec's format, file and options, and names that are unique."""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

from gymnasium import spaces

from adapters.formats.registry import FORMATS, AdvisorSpecError, checked_options
from advice_gym import Advisor

__all__ = ["load_advisor", "load_library"]


def load_advisor(
    format: str,
    path: str | Path | None,
    *,
    observation_space: spaces.Box,
    action_space: spaces.Box,
    name: str | None = None,
    options: Mapping[str, Any] | None = None,
) -> Advisor:
    """Load one advisor of a registered format.

    Args:
        format: a key of `FORMATS`.
        path: its file (``None`` for a path-less format such as ``random``).
        observation_space: the target env's observation space.
        action_space: the target env's action space.
        name: the advisor's name (default: the file's stem, or the format's name).
        options: the format's options.

    Raises:
        AdvisorSpecError: unknown format or option, a missing path, a bad option value.
        advice_gym.AdvisorFileError: a file that is missing, damaged or does not fit the env.

    Examples:
        >>> import gymnasium as gym
        >>> env = gym.make("Pendulum-v1")
        >>> advisor = load_advisor("random", None, observation_space=env.observation_space,
        ...                        action_space=env.action_space, name="noise")
        >>> advisor.name
        'noise'
        >>> load_advisor("zip", "a.zip", observation_space=env.observation_space,
        ...              action_space=env.action_space)
        Traceback (most recent call last):
        ...
        adapters.formats.registry.AdvisorSpecError: advisor a.zip: unknown format 'zip' (known: native, onnx, random, sb3, torchrl, zoo)
    """  # noqa: E501
    who = f"advisor {path}" if path is not None else f"advisor {name or format!r}"
    fmt = FORMATS.get(format)
    if fmt is None:
        raise AdvisorSpecError(
            f"{who}: unknown format {format!r} (known: {', '.join(sorted(FORMATS))})"
        )
    checked = checked_options(fmt, options or {}, who)
    if fmt.needs_path and path is None:
        raise AdvisorSpecError(f"{who}: format {format!r} needs a path to a file")
    if not fmt.needs_path and path is not None:
        raise AdvisorSpecError(f"{who}: format {format!r} takes no file, got {path}")
    if path is not None:
        path = Path(path) if fmt.resolve is None else fmt.resolve(Path(path))
        if not path.exists():
            from advice_gym.errors import AdvisorFileError

            raise AdvisorFileError(path, "does not exist")
    default = path.stem if path is not None else format
    return fmt.loader(
        path,
        name=name or default,
        observation_space=observation_space,
        action_space=action_space,
        **checked,
    )


def _spec_fields(spec: Any) -> tuple[str, Path | None, str | None, dict[str, Any]]:
    """``(format, path, name, options)`` of a mapping or an object with those attributes."""
    get = (
        spec.get
        if isinstance(spec, Mapping)
        else lambda key, default=None: getattr(spec, key, default)
    )
    path = get("path")
    return (
        str(get("format", "native") or "native"),
        None if path is None else Path(path),
        get("name"),
        dict(get("options") or {}),
    )


def load_library(
    specs: Sequence[Any], observation_space: spaces.Box, action_space: spaces.Box
) -> list[Advisor]:
    """Load every advisor a list of specs names, with names that are unique.

    A spec is a mapping (or an object such as the training configuration's ``AdvisorSpec``)
    with ``format``, ``path``, ``name`` and ``options``. An advisor without a name is named
    after its file's stem; when two stems coincide (``hopper.zip`` and ``hopper.onnx``) both
    take their file names instead, and path-less formats are numbered (``random-1``, ...).

    Raises:
        AdvisorSpecError: a bad spec, or two advisors that would share a name.

    Examples:
        >>> import gymnasium as gym
        >>> env = gym.make("Pendulum-v1")
        >>> library = load_library([{"format": "random"}, {"format": "random"}],
        ...                        env.observation_space, env.action_space)
        >>> [advisor.name for advisor in library]
        ['random-1', 'random-2']
    """
    fields = [_spec_fields(spec) for spec in specs]
    names = _default_names(fields)
    return [
        load_advisor(
            fmt,
            path,
            name=name,
            options=options,
            observation_space=observation_space,
            action_space=action_space,
        )
        for (fmt, path, _, options), name in zip(fields, names, strict=True)
    ]


def _default_names(fields: list[tuple[str, Path | None, str | None, dict[str, Any]]]) -> list[str]:
    stems = [
        path.stem if path is not None else fmt for fmt, path, name, _ in fields if name is None
    ]
    pathless: dict[str, int] = {}
    names: list[str] = []
    for fmt, path, name, _ in fields:
        if name is not None:
            names.append(name)
        elif path is None:
            pathless[fmt] = pathless.get(fmt, 0) + 1
            names.append(f"{fmt}-{pathless[fmt]}")
        else:
            names.append(path.name if stems.count(path.stem) > 1 else path.stem)
    for i, name in enumerate(names):
        if name in names[:i]:
            first = names.index(name)
            raise AdvisorSpecError(
                f"advisors {first + 1} and {i + 1} of the library would both be named "
                f"{name!r}; give one another name (name: in YAML, ',name=...' after --advisor)"
            )
    return names
