"""Advisors from Stable-Baselines3 ``.zip`` files, loaded without unpickling anything.

``BaseAlgorithm.load`` unpickles (cloudpickle) every ``:serialized:`` entry of the zip's
``data`` file, so opening an untrusted model runs code from it. This loader instead reads
``data`` as JSON, reads ``policy.pth`` with ``torch.load(weights_only=True)``, and rebuilds the
deterministic actor from the known parameter names as a numpy
`MLPAdvisor`:

============  ==========================================  =========================
algorithm     parameters                                  deterministic action
============  ==========================================  =========================
TD3, DDPG     ``actor.mu.{0,2,...}``                      ``tanh(mu(obs))``, unscaled
SAC           ``actor.latent_pi.*`` + ``actor.mu``        ``tanh(mu(latent))``, unscaled
PPO, A2C      ``mlp_extractor.policy_net.*`` + ``action_net``   the mean, clipped
============  ==========================================  =========================

Squashed actions are declared as ``Box(-1, 1)`` and mapped onto the bounds saved in the zip
(the source task's), which is SB3's ``unscale_action``: the advice is ``model.predict``, then
clipped to the target's bounds (see `advice_gym.advisors.library`).
``VecNormalize`` statistics are read from their pickle by a restricted unpickler that builds
numpy arrays and inert records only.
"""

from __future__ import annotations

import io
import json
import pickle
import re
import zipfile
from pathlib import Path
from typing import Any

import numpy as np
from gymnasium import spaces

from adapters._optional import require
from adapters.formats.registry import AdvisorFormat, Option, register_format
from advice_gym import MLPAdvisor, Normalize
from advice_gym.errors import AdvisorFileError

__all__ = ["load_sb3_advisor", "load_vecnormalize_stats"]

_ACTIVATIONS = {
    "ReLU": "relu",
    "Tanh": "tanh",
    "ELU": "elu",
    "Sigmoid": "sigmoid",
    "Identity": "identity",
}
_PREFIXES = {
    "td3": ("actor.mu.", None),
    "sac": ("actor.latent_pi.", "actor.mu."),
    "actor_critic": ("mlp_extractor.policy_net.", "action_net."),
}


def load_sb3_advisor(
    path: str | Path,
    *,
    observation_space: spaces.Box,
    action_space: spaces.Box,
    name: str | None = None,
    vecnormalize: str | Path | None = None,
    allow_pickle: bool = False,
) -> MLPAdvisor:
    """Load the deterministic actor of a TD3, DDPG, SAC, PPO or A2C model saved by SB3.

    Args:
        path: the ``.zip`` written by ``model.save()``.
        observation_space: the env's observation space (its shape must match the model's).
        action_space: the env's action space (its shape must match; it gives the bounds).
        name: the advisor's name (default: the file's stem).
        vecnormalize: a ``VecNormalize`` file saved with ``VecNormalize.save`` whose
            observation statistics the model was trained with.
        allow_pickle: permit full unpickling of ``policy.pth`` (only for files you trust).

    Returns:
        An `MLPAdvisor`; within a `GuidedEnv` its advice
        equals ``model.predict(obs, deterministic=True)``.

    Raises:
        AdvisorFileError: the file is not an SB3 zip, is damaged, holds an unsupported policy,
            or does not fit the env's spaces.
    """
    torch = require("torch", "sb3", "Loading Stable-Baselines3 advisors")
    path = Path(path)
    data, state = _read_zip(path, torch, allow_pickle)
    _check_space(path, data, "observation_space", observation_space)
    _check_space(path, data, "action_space", action_space)
    family = _family(path, state)
    hidden_prefix, head_prefix = _PREFIXES[family]
    activation = _activation(path, data, default="tanh" if family == "actor_critic" else "relu")
    weights, biases = _linear_layers(path, state, hidden_prefix)
    if head_prefix is not None:
        head_w, head_b = _linear(path, state, head_prefix)
        weights.append(head_w)
        biases.append(head_b)
    squashed = family != "actor_critic"
    transform = None
    if vecnormalize is not None:
        stats = load_vecnormalize_stats(vecnormalize, allow_pickle=allow_pickle)
        if stats["mean"].shape != observation_space.shape:
            raise AdvisorFileError(
                vecnormalize,
                f"its statistics have shape {stats['mean'].shape}, the "
                f"observations {observation_space.shape}",
            )
        if stats["norm_obs"]:
            transform = Normalize(
                stats["mean"], stats["var"], clip=stats["clip_obs"], epsilon=stats["epsilon"]
            )
    if weights[0].shape[0] != int(np.prod(observation_space.shape)):
        raise AdvisorFileError(
            path,
            f"the policy takes {weights[0].shape[0]} inputs, the observations have "
            f"{int(np.prod(observation_space.shape))} features",
        )
    if weights[-1].shape[1] != int(np.prod(action_space.shape)):
        raise AdvisorFileError(
            path,
            f"the policy gives {weights[-1].shape[1]} actions, the env takes "
            f"{int(np.prod(action_space.shape))}",
        )
    return MLPAdvisor(
        weights,
        biases,
        name=name or path.stem,
        activation=activation,
        output_activation="tanh" if squashed else "identity",
        observation_transform=transform,
        action_space=spaces.Box(-1.0, 1.0, action_space.shape) if squashed else None,
        source_action_space=_saved_bounds(path, data, action_space),
        metadata={"source": "stable-baselines3", "file": str(path), "family": family},
    )


def _read_zip(path: Path, torch: Any, allow_pickle: bool) -> tuple[dict[str, Any], dict[str, Any]]:
    try:
        archive = zipfile.ZipFile(path)
    except FileNotFoundError:
        raise AdvisorFileError(path, "does not exist") from None
    except (zipfile.BadZipFile, OSError) as exc:
        raise AdvisorFileError(path, f"is not a Stable-Baselines3 zip ({exc})") from exc
    with archive:
        names = set(archive.namelist())
        missing = {"data", "policy.pth"} - names
        if missing:
            raise AdvisorFileError(
                path, f"is not a Stable-Baselines3 model: no {sorted(missing)} in the zip"
            )
        try:
            data = json.loads(archive.read("data"))
            raw_policy = archive.read("policy.pth")
        except (zipfile.BadZipFile, OSError, EOFError) as exc:
            raise AdvisorFileError(path, f"is truncated or corrupted ({exc})") from exc
        except json.JSONDecodeError as exc:
            raise AdvisorFileError(path, f"has a corrupted 'data' entry ({exc})") from exc
    try:
        state = torch.load(
            io.BytesIO(raw_policy), map_location="cpu", weights_only=not allow_pickle
        )
    except pickle.UnpicklingError as exc:
        raise AdvisorFileError(
            path,
            "policy.pth holds objects other than tensors; refusing to unpickle them "
            "(pass allow_pickle=True only for a file you trust)",
        ) from exc
    except Exception as exc:
        raise AdvisorFileError(path, f"policy.pth cannot be read ({exc})") from exc
    if not isinstance(state, dict):
        raise AdvisorFileError(path, "policy.pth is not a state dict")
    return data, {k: v.detach().cpu().numpy() for k, v in state.items() if hasattr(v, "numpy")}


def _check_space(path: Path, data: dict[str, Any], key: str, space: spaces.Box) -> None:
    entry = data.get(key)
    if not isinstance(entry, dict) or "_shape" not in entry:
        return  # older files: the weight shapes are checked instead
    type_name = str(entry.get(":type:", ""))
    if "Box" not in type_name:
        raise AdvisorFileError(
            path, f"its {key} is {type_name or 'unknown'}; only Box is supported"
        )
    shape = entry["_shape"]
    shape = tuple(json.loads(shape) if isinstance(shape, str) else shape)
    if shape != tuple(space.shape):
        what = key.replace("_space", "")
        raise AdvisorFileError(
            path, f"the model's {what} shape is {shape} but the environment's is {space.shape}"
        )


def _saved_bounds(path: Path, data: dict[str, Any], space: spaces.Box) -> spaces.Box | None:
    """The action bounds saved in ``data`` (SB3 writes them as numpy's text), or None."""
    entry = data.get("action_space")
    if not isinstance(entry, dict) or "low" not in entry or "high" not in entry:
        return None  # older files: the target's bounds are taken for the source's
    try:
        low, high = (
            np.array(str(entry[key]).replace("[", " ").replace("]", " ").split(), dtype=np.float32)
            for key in ("low", "high")
        )
        return spaces.Box(low.reshape(space.shape), high.reshape(space.shape), space.shape)
    except ValueError as exc:
        raise AdvisorFileError(
            path, f"its saved action bounds {entry['low']!r} and {entry['high']!r} are unreadable"
        ) from exc


def _family(path: Path, state: dict[str, Any]) -> str:
    keys = set(state)
    if any(k.startswith("actor.mu.0.") for k in keys):
        return "td3"
    if any(k.startswith("actor.latent_pi.") for k in keys):
        return "sac"
    if any(k.startswith("mlp_extractor.policy_net.") for k in keys) or "action_net.weight" in keys:
        return "actor_critic"
    extractor = [k for k in keys if "features_extractor" in k]
    detail = f" (it has a custom features extractor: {sorted(extractor)[:3]})" if extractor else ""
    raise AdvisorFileError(
        path,
        "holds an unsupported policy: expected the MLP actor of TD3, DDPG, SAC, PPO or "
        f"A2C{detail}",
    )


def _activation(path: Path, data: dict[str, Any], default: str) -> str:
    kwargs = data.get("policy_kwargs") or {}
    text = kwargs.get("activation_fn") if isinstance(kwargs, dict) else None
    if not text:
        return default
    match = re.search(r"\.(\w+)'>", str(text))
    if match is None or match.group(1) not in _ACTIVATIONS:
        raise AdvisorFileError(path, f"uses an unsupported activation {text}")
    return _ACTIVATIONS[match.group(1)]


def _linear(path: Path, state: dict[str, Any], prefix: str) -> tuple[np.ndarray, np.ndarray]:
    try:
        return state[prefix + "weight"].T, state[prefix + "bias"]
    except KeyError as exc:
        raise AdvisorFileError(path, f"is missing parameter {exc.args[0]!r}") from exc


def _linear_layers(
    path: Path, state: dict[str, Any], prefix: str
) -> tuple[list[np.ndarray], list[np.ndarray]]:
    indices = sorted(
        {
            int(m.group(1))
            for k in state
            if (m := re.match(re.escape(prefix) + r"(\d+)\.weight$", k))
        }
    )
    if not indices:
        raise AdvisorFileError(path, f"has no layers under {prefix!r}")
    weights, biases = [], []
    for i in indices:
        w, b = _linear(path, state, f"{prefix}{i}.")
        weights.append(w)
        biases.append(b)
    return weights, biases


# --------------------------------------------------------------------------- VecNormalize
class _Record:
    """An inert stand-in for any class in a VecNormalize pickle: it only stores state."""

    def __init__(self, *args: Any, **kwargs: Any) -> None:
        self.__dict__["_args"] = args

    def __setstate__(self, state: Any) -> None:
        if isinstance(state, tuple) and len(state) == 2 and isinstance(state[1], dict):
            state = {**(state[0] or {}), **state[1]}
        if isinstance(state, dict):
            self.__dict__.update(state)
        else:
            self.__dict__["_state"] = state


_NUMPY_GLOBALS = {
    ("numpy.core.multiarray", "_reconstruct"),
    ("numpy._core.multiarray", "_reconstruct"),
    ("numpy.core.multiarray", "scalar"),
    ("numpy._core.multiarray", "scalar"),
    ("numpy", "ndarray"),
    ("numpy", "dtype"),
    ("_codecs", "encode"),
}
_RECORD_MODULES = ("stable_baselines3.", "gymnasium.", "gym.", "numpy.random")


class _RestrictedUnpickler(pickle.Unpickler):
    def find_class(self, module: str, name: str) -> Any:
        if (module, name) in _NUMPY_GLOBALS:
            return super().find_class(module, name)
        if module == "collections" and name == "OrderedDict":
            return dict
        if module.startswith(_RECORD_MODULES):
            return type(name, (_Record,), {})
        raise pickle.UnpicklingError(f"forbidden global {module}.{name}")


def load_vecnormalize_stats(path: str | Path, *, allow_pickle: bool = False) -> dict[str, Any]:
    """Read the observation statistics of a file written by ``VecNormalize.save``.

    Without ``allow_pickle`` the pickle is read by a restricted unpickler: numpy arrays are
    rebuilt, every other object becomes an inert record, and any other global (a function to
    call, a module) is refused.

    Returns:
        ``{"mean", "var", "clip_obs", "epsilon", "norm_obs"}``.
    """
    path = Path(path)
    try:
        raw = path.read_bytes()
    except OSError as exc:
        raise AdvisorFileError(path, f"cannot be read ({exc.strerror or exc})") from exc
    try:
        obj = pickle.loads(raw) if allow_pickle else _RestrictedUnpickler(io.BytesIO(raw)).load()
    except pickle.UnpicklingError as exc:
        raise AdvisorFileError(path, f"is not a plain VecNormalize file ({exc})") from exc
    except Exception as exc:
        raise AdvisorFileError(path, f"is not a VecNormalize file, or is damaged ({exc})") from exc
    fields = obj if isinstance(obj, dict) else getattr(obj, "__dict__", {})
    rms = fields.get("obs_rms")
    rms_fields = rms if isinstance(rms, dict) else getattr(rms, "__dict__", {})
    if "mean" not in rms_fields or "var" not in rms_fields:
        raise AdvisorFileError(path, "has no observation statistics (obs_rms.mean / obs_rms.var)")
    if isinstance(rms_fields["mean"], dict):
        raise AdvisorFileError(path, "holds per-key statistics of a Dict observation: unsupported")
    return {
        "mean": np.asarray(rms_fields["mean"], dtype=np.float64),
        "var": np.asarray(rms_fields["var"], dtype=np.float64),
        "clip_obs": float(fields.get("clip_obs", 10.0)),
        "epsilon": float(fields.get("epsilon", 1e-8)),
        "norm_obs": bool(fields.get("norm_obs", True)),
    }


register_format(
    AdvisorFormat(
        "sb3",
        lambda path, **kwargs: load_sb3_advisor(path, **kwargs),
        "Stable-Baselines3 zips (TD3, DDPG, SAC, PPO, A2C), read without unpickling",
        {
            "vecnormalize": Option((str,), "a VecNormalize file the model was trained with"),
            "allow_pickle": Option(
                (bool,), "unpickle policy.pth fully (trusted files only)", False
            ),
        },
    )
)
