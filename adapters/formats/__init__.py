"""Advisor formats: one registry from a format's name to its loader and options.

A configuration (``advice.advisors`` in YAML) or the command line (``--advisor``) names an
advisor by format, path, name and options; `load_library` turns a list of such specs
into advisors. Each format imports its heavy library (torch, ONNX Runtime) only when a file of
that format is loaded. Adding a format is one `register_format` call:

    >>> from adapters.formats import FORMATS
    >>> sorted(FORMATS)
    ['native', 'onnx', 'random', 'sb3', 'torchrl', 'zoo']
"""

from __future__ import annotations

from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
from gymnasium import spaces

from advice_gym import Advisor, RandomAdvisor, load_actor

__all__ = [
    "FORMATS",
    "AdvisorFormat",
    "AdvisorSpecError",
    "Option",
    "load_advisor",
    "library_for_config",
    "load_library",
    "parse_advisor_argument",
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


# ----------------------------------------------------------------------------- the formats
def _native(path: Path, **kwargs: Any) -> Advisor:
    return load_actor(path, **kwargs)


def _sb3(path: Path, **kwargs: Any) -> Advisor:
    from adapters.formats.sb3 import load_sb3_advisor

    return load_sb3_advisor(path, **kwargs)


def _source_box(action_space: spaces.Box, low: Any, high: Any) -> spaces.Box | None:
    if low is None and high is None:
        return None
    lo = action_space.low if low is None else np.broadcast_to(low, action_space.shape)
    hi = action_space.high if high is None else np.broadcast_to(high, action_space.shape)
    return spaces.Box(np.asarray(lo, np.float32), np.asarray(hi, np.float32), action_space.shape)


def _onnx(path: Path, *, low: Any = None, high: Any = None, **kwargs: Any) -> Advisor:
    from adapters.formats.onnx import OnnxAdvisor

    source = _source_box(kwargs["action_space"], low, high)
    return OnnxAdvisor(path, source_action_space=source, **kwargs)


def _torchrl(path: Path, **kwargs: Any) -> Advisor:
    from adapters.formats.torchrl import load_torchrl_advisor

    return load_torchrl_advisor(path, **kwargs)


def _zoo_file(entry: Path) -> Path:
    from advice_gym.zoo import ZOO_DIR

    path = ZOO_DIR / f"{entry.name}.safetensors"
    if not path.exists():
        shipped = ", ".join(sorted(p.stem for p in ZOO_DIR.glob("*.safetensors")))
        raise AdvisorSpecError(f"advisor {entry}: the zoo has no such advisor (it has {shipped})")
    return path


def _random(path: None, *, name: str, action_space: spaces.Box, **_: Any) -> Advisor:
    return RandomAdvisor(action_space, name=name)


_BOUND = Option(
    (float, int, list), "the source task's action bound(s), a number or one per dimension"
)
register_format(
    AdvisorFormat("native", _native, "advice-gym's safetensors actor files (numpy only)")
)
register_format(
    AdvisorFormat(
        "sb3",
        _sb3,
        "Stable-Baselines3 zips (TD3, DDPG, SAC, PPO, A2C), read without unpickling",
        {
            "vecnormalize": Option((str,), "a VecNormalize file the model was trained with"),
            "allow_pickle": Option(
                (bool,), "unpickle policy.pth fully (trusted files only)", False
            ),
        },
    )
)
register_format(
    AdvisorFormat(
        "onnx",
        _onnx,
        "ONNX policy graphs (one input, one output), run with ONNX Runtime",
        {
            "squashed": Option((bool,), "the graph outputs actions in [-1, 1]", False),
            "low": _BOUND,
            "high": _BOUND,
        },
    )
)
register_format(
    AdvisorFormat(
        "torchrl",
        _torchrl,
        "TorchRL MLP actors saved as weights-only state dicts",
        {
            "kind": Option((str,), "the actor", "tanh_normal", ("tanh_normal", "mlp")),
            "activation": Option((str,), "the hidden activation", "tanh"),
            "output_activation": Option((str,), "kind=mlp: the last activation", "identity"),
            "low": _BOUND,
            "high": _BOUND,
        },
    )
)
register_format(
    AdvisorFormat(
        "zoo",
        _native,
        "a shipped advisor, by name (see advice-gym zoo list): path: td3-Walker2dBigFoot",
        resolve=_zoo_file,
    )
)
register_format(
    AdvisorFormat(
        "random",
        _random,
        "uniform random actions (no file); the paper's random advisor",
        needs_path=False,
    )
)


# ----------------------------------------------------------------------------- loading
def _checked_options(fmt: AdvisorFormat, options: Mapping[str, Any], who: str) -> dict[str, Any]:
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
        adapters.formats.AdvisorSpecError: advisor a.zip: unknown format 'zip' (known: native, onnx, random, sb3, torchrl, zoo)
    """  # noqa: E501
    who = f"advisor {path}" if path is not None else f"advisor {name or format!r}"
    fmt = FORMATS.get(format)
    if fmt is None:
        raise AdvisorSpecError(
            f"{who}: unknown format {format!r} (known: {', '.join(sorted(FORMATS))})"
        )
    checked = _checked_options(fmt, options or {}, who)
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


def library_for_config(
    config: Any, extra_specs: Sequence[Any] = (), *, zoo: str | None = None
) -> list[Advisor]:
    """The advisors of a training run: ``config.advice.advisors``, then ``extra_specs``, then
    the shipped advisors for ``zoo`` (e.g. ``"td3-Hopper*"``); spaces from ``config.env_id``.

    Examples:
        >>> from advice_gym.algorithms import load_config
        >>> config = load_config(
        ...     overrides={"env_id": "Hopper-v5", "advice.advisors": [{"format": "random"}]}
        ... )
        >>> [a.name for a in library_for_config(config, zoo="td3-HopperBigFoot")]
        ['random-1', 'td3-HopperBigFoot']
    """
    from adapters.source_tasks import make_task

    probe = make_task(config.env_id, **config.env_kwargs)
    obs_space, act_space = probe.observation_space, probe.action_space
    probe.close()
    if not isinstance(obs_space, spaces.Box) or not isinstance(act_space, spaces.Box):
        raise ValueError(f"{config.env_id}: the trainer needs Box observation and action spaces")
    specs = [*config.advice.advisors, *extra_specs]
    advisors = load_library(specs, obs_space, act_space)
    if zoo:
        from advice_gym.zoo import load_zoo

        advisors += load_zoo(zoo)
    return advisors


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


def parse_advisor_argument(text: str) -> dict[str, Any]:
    """Parse the command line's ``--advisor PATH[:FORMAT][,KEY=VALUE...]`` into a spec.

    A format that takes no file is given alone (``random``, ``random,name=noise``). Values are
    read as YAML scalars (``true``, ``1.5``, ``[-1, 1]``).

    Examples:
        >>> parse_advisor_argument("policy.onnx:onnx,squashed=true,name=cheetah")
        {'path': 'policy.onnx', 'format': 'onnx', 'name': 'cheetah', 'options': {'squashed': True}}
        >>> parse_advisor_argument("random")
        {'path': None, 'format': 'random', 'name': None, 'options': {}}
    """
    import yaml

    head, *pairs = text.split(",")
    options: dict[str, Any] = {}
    name = None
    for pair in pairs:
        key, sep, value = pair.partition("=")
        if not sep or not key.strip():
            raise AdvisorSpecError(
                f"--advisor {text!r}: expected KEY=VALUE after the comma, got {pair!r}"
            )
        parsed = yaml.safe_load(value) if value.strip() else None
        if key.strip() == "name":
            name = str(value.strip())
        else:
            options[key.strip()] = parsed
    if head in FORMATS and not FORMATS[head].needs_path:
        return {"path": None, "format": head, "name": name, "options": options}
    path, sep, fmt = head.rpartition(":")
    if not sep or fmt not in FORMATS:
        if sep and fmt and "/" not in fmt and "\\" not in fmt:
            raise AdvisorSpecError(
                f"--advisor {text!r}: unknown format {fmt!r} (known: {', '.join(sorted(FORMATS))})"
            )
        path, fmt = head, "native"
    if not path:
        raise AdvisorSpecError(f"--advisor {text!r}: no file given")
    return {"path": path, "format": fmt, "name": name, "options": options}
