"""The registry of advisor formats: a format's name, its loader and the options it declares.

Each format module registers itself (`register_format`) with the options it takes;
`adapters.formats` imports them all.
"""

from __future__ import annotations

from collections.abc import Callable, Mapping
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from advice_gym import Advisor

__all__ = [
    "FORMATS",
    "AdvisorFormat",
    "AdvisorSpecError",
    "Loader",
    "Option",
    "checked_options",
    "register_format",
]


class AdvisorSpecError(ValueError):
    """An advisor spec that cannot be used: unknown format or option, missing path, bad value."""


@dataclass(frozen=True)
class Option:
    """An option of a format: its accepted Python types, default and meaning."""

    types: tuple[type, ...]
    help: str
    default: Any = None
    choices: tuple[Any, ...] | None = None


Loader = Callable[..., Advisor]
"""``loader(path, *, name, observation_space, action_space, **options) -> Advisor``."""


@dataclass(frozen=True)
class AdvisorFormat:
    """A registered advisor format.

    Attributes:
        name: what specs call it (``format: onnx``).
        loader: builds the advisor; called with the path (``None`` for path-less formats),
            keyword arguments ``name``, ``observation_space``, ``action_space`` and the options.
        description: one line for help texts.
        options: the options a spec may give, by name.
        needs_path: whether a spec must name a file.
        resolve: turns the spec's path into the file to load (e.g. a zoo entry's name into
            the shipped file); ``None`` when the path is the file.
    """

    name: str
    loader: Loader
    description: str
    options: Mapping[str, Option] = field(default_factory=dict)
    needs_path: bool = True
    resolve: Callable[[Path], Path] | None = None


FORMATS: dict[str, AdvisorFormat] = {}
"""The registered formats, by name."""


def register_format(fmt: AdvisorFormat) -> AdvisorFormat:
    """Add ``fmt`` to `FORMATS` (a name may be registered once)."""
    if fmt.name in FORMATS:
        raise ValueError(f"an advisor format named {fmt.name!r} is already registered")
    FORMATS[fmt.name] = fmt
    return fmt


def checked_options(fmt: AdvisorFormat, options: Mapping[str, Any], who: str) -> dict[str, Any]:
    """``options`` checked against what ``fmt`` declares (names, types, choices).

    Raises:
        AdvisorSpecError: an option ``fmt`` does not take, or a value of the wrong type.
    """
    checked: dict[str, Any] = {}
    for key, value in options.items():
        option = fmt.options.get(key)
        if option is None:
            known = ", ".join(sorted(fmt.options)) or "none"
            raise AdvisorSpecError(
                f"{who}: format {fmt.name!r} has no option {key!r} (its options: {known})"
            )
        is_bool = isinstance(value, bool)
        if value is not None and (
            not isinstance(value, option.types) or (is_bool and bool not in option.types)
        ):
            wanted = " or ".join(t.__name__ for t in option.types)
            raise AdvisorSpecError(f"{who}: option {key!r} must be {wanted}, got {value!r}")
        if option.choices is not None and value not in option.choices:
            raise AdvisorSpecError(
                f"{who}: option {key!r} must be one of {list(option.choices)}, got {value!r}"
            )
        checked[key] = value
    return checked
