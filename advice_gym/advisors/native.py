"""advice-gym's own actor format: safetensors weights with JSON metadata, in one file.

A ``.safetensors`` file holds the layers (``layers.{i}.weight`` as ``(out, in)``, the
``torch.nn.Linear`` convention, and ``layers.{i}.bias``), optional observation normalisation
(``obs_norm.mean``, ``obs_norm.var``), and under the header's ``__metadata__["advice_gym"]`` a
JSON document: architecture, observation and action spaces, output bounds, normalisation
settings, source task, training steps and measured return.

The file is read and written with numpy alone (the layout is the public safetensors one, so
the ``safetensors`` package and torch read these files too). Nothing in it is executed.
"""

from __future__ import annotations

import json
import math
import struct
from collections.abc import Mapping
from pathlib import Path
from typing import Any

import numpy as np
from gymnasium import spaces
from numpy.typing import NDArray

from advice_gym.advisors.mlp import MLPAdvisor
from advice_gym.advisors.transforms import Normalize
from advice_gym.errors import AdvisorFileError
from advice_gym.files import atomic_write

__all__ = [
    "FORMAT",
    "save_actor",
    "load_actor",
    "read_actor_metadata",
    "read_safetensors",
    "write_safetensors",
]

FORMAT = "advice-gym-actor"
VERSION = 1
_DTYPES = {"F32": np.float32, "F64": np.float64, "F16": np.float16, "I64": np.int64}
_NAMES = {np.dtype(v): k for k, v in _DTYPES.items()}
_MAX_HEADER = 100 * 1024 * 1024


# --------------------------------------------------------------------------- safetensors I/O
def write_safetensors(
    path: str | Path, tensors: Mapping[str, NDArray[Any]], metadata: Mapping[str, str]
) -> None:
    """Write ``tensors`` and string ``metadata`` to ``path`` atomically, safetensors layout."""
    header: dict[str, Any] = {"__metadata__": dict(metadata)}
    blobs: list[bytes] = []
    offset = 0
    for name in sorted(tensors):
        array = np.ascontiguousarray(tensors[name])
        if array.dtype not in _NAMES:
            raise TypeError(
                f"write_safetensors: tensor {name!r} has unsupported dtype {array.dtype}"
            )
        blob = array.astype(array.dtype.newbyteorder("<"), copy=False).tobytes()
        header[name] = {
            "dtype": _NAMES[array.dtype],
            "shape": list(array.shape),
            "data_offsets": [offset, offset + len(blob)],
        }
        blobs.append(blob)
        offset += len(blob)
    encoded = json.dumps(header, separators=(",", ":")).encode()
    encoded += b" " * (-len(encoded) % 8)
    atomic_write(Path(path), struct.pack("<Q", len(encoded)) + encoded + b"".join(blobs))


def read_safetensors(path: str | Path) -> tuple[dict[str, NDArray[Any]], dict[str, str]]:
    """Read a safetensors file: ``(tensors, metadata)``. Raises `AdvisorFileError`."""
    path = Path(path)
    try:
        raw = path.read_bytes()
    except OSError as exc:
        raise AdvisorFileError(path, f"cannot be read ({exc.strerror or exc})") from exc
    if len(raw) < 8:
        raise AdvisorFileError(path, f"is not a safetensors file (only {len(raw)} bytes)")
    (size,) = struct.unpack("<Q", raw[:8])
    if size > _MAX_HEADER or 8 + size > len(raw):
        raise AdvisorFileError(
            path, "is not a safetensors file, or is truncated (its header length is impossible)"
        )
    try:
        header = json.loads(raw[8 : 8 + size])
    except (UnicodeDecodeError, json.JSONDecodeError) as exc:
        raise AdvisorFileError(path, f"is not a safetensors file (bad header: {exc})") from exc
    if not isinstance(header, dict):
        raise AdvisorFileError(path, "is not a safetensors file (the header is not an object)")
    metadata = header.pop("__metadata__", None) or {}
    data = memoryview(raw)[8 + size :]
    tensors: dict[str, NDArray[Any]] = {}
    for name, entry in header.items():
        try:
            dtype = _DTYPES[entry["dtype"]]
            shape = tuple(int(d) for d in entry["shape"])
            begin, end = (int(o) for o in entry["data_offsets"])
        except (KeyError, TypeError, ValueError) as exc:
            raise AdvisorFileError(path, f"tensor {name!r} has a malformed entry: {entry}") from exc
        expected = int(np.prod(shape)) * np.dtype(dtype).itemsize
        if end > len(data):
            raise AdvisorFileError(
                path, f"is truncated: tensor {name!r} ends at byte {end}, the data has {len(data)}"
            )
        if end - begin != expected or begin < 0:
            raise AdvisorFileError(
                path,
                f"is corrupted: tensor {name!r} of shape {shape} needs {expected} bytes, "
                f"its offsets give {end - begin}",
            )
        tensors[name] = np.frombuffer(data[begin:end], dtype=np.dtype(dtype).newbyteorder("<"))
        tensors[name] = tensors[name].reshape(shape).astype(dtype)
    return tensors, {str(k): str(v) for k, v in metadata.items()}


# --------------------------------------------------------------------------- spaces in JSON
def _bound(value: float) -> float | str:
    return float(value) if math.isfinite(value) else ("inf" if value > 0 else "-inf")


def box_to_json(box: spaces.Box) -> dict[str, Any]:
    """A ``Box`` as plain JSON (infinite bounds as the strings ``"inf"``/``"-inf"``)."""
    return {
        "shape": list(box.shape),
        "low": [_bound(float(v)) for v in box.low.reshape(-1)],
        "high": [_bound(float(v)) for v in box.high.reshape(-1)],
        "dtype": str(box.dtype),
    }


def box_from_json(data: Mapping[str, Any]) -> spaces.Box:
    """Inverse of `box_to_json`."""
    shape = tuple(int(d) for d in data["shape"])
    dtype = np.dtype(data.get("dtype", "float32"))
    low = np.array([float(v) for v in data["low"]], dtype=dtype).reshape(shape)
    high = np.array([float(v) for v in data["high"]], dtype=dtype).reshape(shape)
    return spaces.Box(low, high, shape, dtype=dtype)


# --------------------------------------------------------------------------- actors
def save_actor(
    path: str | Path,
    advisor: MLPAdvisor,
    *,
    observation_space: spaces.Box,
    action_space: spaces.Box,
    source_task: str | None = None,
    training_steps: int | None = None,
    measured_return: float | None = None,
    extra: Mapping[str, Any] | None = None,
) -> Path:
    """Write an `MLPAdvisor` in the native format (atomically).

    Args:
        path: the ``.safetensors`` file to write.
        advisor: the actor. Its ``action_space`` (if any) is stored as the bounds of the
            network's outputs; a `Normalize` transform is stored too.
        observation_space: the observation space it acts on.
        action_space: the action space of the task it was trained on.
        source_task: the task it was trained on (e.g. a Gymnasium id).
        training_steps: environment steps of its training.
        measured_return: its measured evaluation return.
        extra: more JSON-serialisable metadata.

    Returns:
        The path written.
    """
    transform = advisor.observation_transform
    if transform is not None and not isinstance(transform, Normalize):
        raise ValueError(
            f"save_actor: advisor {advisor.name!r} has a {type(transform).__name__} observation "
            "transform; only Normalize can be stored"
        )
    tensors: dict[str, NDArray[Any]] = {}
    for i, (w, b) in enumerate(zip(advisor.weights, advisor.biases, strict=True)):
        tensors[f"layers.{i}.weight"] = w.T
        tensors[f"layers.{i}.bias"] = b
    normalization = None
    if isinstance(transform, Normalize):
        tensors["obs_norm.mean"] = transform.mean.astype(np.float64)
        tensors["obs_norm.var"] = (1.0 / transform.scale.astype(np.float64) ** 2).astype(np.float64)
        normalization = {"clip": transform.clip, "epsilon": 0.0}
    meta = {
        "format": FORMAT,
        "version": VERSION,
        "name": advisor.name,
        "architecture": {
            "sizes": [advisor.input_size] + [int(w.shape[1]) for w in advisor.weights],
            "activation": advisor.activation,
            "output_activation": advisor.output_activation,
        },
        "observation_space": box_to_json(observation_space),
        "action_space": box_to_json(action_space),
        "output_space": None if advisor.action_space is None else box_to_json(advisor.action_space),
        "normalization": normalization,
        "source_task": source_task,
        "training_steps": training_steps,
        "measured_return": measured_return,
        "extra": dict(extra or {}),
    }
    path = Path(path)
    write_safetensors(path, tensors, {"advice_gym": json.dumps(meta)})
    return path


def read_actor_metadata(path: str | Path) -> dict[str, Any]:
    """Return the JSON metadata of a native actor file."""
    return _parse(Path(path))[1]


def load_actor(
    path: str | Path,
    *,
    name: str | None = None,
    observation_space: spaces.Box | None = None,
    action_space: spaces.Box | None = None,
) -> MLPAdvisor:
    """Load a native actor file as an `MLPAdvisor`.

    Args:
        path: the ``.safetensors`` file.
        name: the advisor's name (default: the stored one).
        observation_space: when given, the stored observation shape must match it.
        action_space: when given, the stored action shape must match it.

    Raises:
        AdvisorFileError: for a file that is not a native actor, is damaged, or does not fit.

    Examples:
        >>> import tempfile, numpy as np
        >>> from gymnasium import spaces
        >>> from advice_gym import MLPAdvisor
        >>> actor = MLPAdvisor([np.ones((2, 1))], [np.zeros(1)], name="a")
        >>> box = spaces.Box(-1.0, 1.0, (1,))
        >>> path = save_actor(tempfile.mkdtemp() + "/a.safetensors", actor,
        ...                   observation_space=spaces.Box(-5.0, 5.0, (2,)), action_space=box)
        >>> round(float(load_actor(path)(np.array([[0.1, 0.2]]))[0, 0]), 4)  # tanh(0.3)
        0.2913
    """
    path = Path(path)
    tensors, meta = _parse(path)
    arch = meta["architecture"]
    sizes = [int(s) for s in arch["sizes"]]
    weights, biases = [], []
    for i in range(len(sizes) - 1):
        try:
            w, b = tensors[f"layers.{i}.weight"], tensors[f"layers.{i}.bias"]
        except KeyError as exc:
            raise AdvisorFileError(path, f"is missing tensor {exc.args[0]!r}") from exc
        if w.shape != (sizes[i + 1], sizes[i]) or b.shape != (sizes[i + 1],):
            raise AdvisorFileError(
                path,
                f"layer {i} has weight {w.shape} and bias {b.shape}; the architecture "
                f"{sizes} needs {(sizes[i + 1], sizes[i])} and {(sizes[i + 1],)}",
            )
        weights.append(w.T)
        biases.append(b)
    stored_obs = box_from_json(meta["observation_space"])
    stored_act = box_from_json(meta["action_space"])
    _check_shape(path, "observation", stored_obs.shape, observation_space)
    _check_shape(path, "action", stored_act.shape, action_space)
    transform = None
    if meta.get("normalization"):
        norm = meta["normalization"]
        transform = Normalize(
            tensors["obs_norm.mean"],
            tensors["obs_norm.var"],
            clip=norm.get("clip"),
            epsilon=float(norm.get("epsilon", 0.0)),
        )
    output = meta.get("output_space")
    try:
        return MLPAdvisor(
            weights,
            biases,
            name=name or meta.get("name") or path.stem,
            activation=arch["activation"],
            output_activation=arch["output_activation"],
            observation_transform=transform,
            action_space=None if output is None else box_from_json(output),
            source_action_space=stored_act,
            metadata=meta,
        )
    except ValueError as exc:
        raise AdvisorFileError(path, str(exc)) from exc


def _parse(path: Path) -> tuple[dict[str, NDArray[Any]], dict[str, Any]]:
    tensors, metadata = read_safetensors(path)
    if "advice_gym" not in metadata:
        raise AdvisorFileError(
            path, "is a safetensors file but not an advice-gym actor (no 'advice_gym' metadata)"
        )
    try:
        meta = json.loads(metadata["advice_gym"])
    except json.JSONDecodeError as exc:
        raise AdvisorFileError(path, f"has corrupted advice-gym metadata ({exc})") from exc
    if meta.get("format") != FORMAT:
        raise AdvisorFileError(path, f"has format {meta.get('format')!r}, expected {FORMAT!r}")
    if int(meta.get("version", 0)) > VERSION:
        raise AdvisorFileError(
            path, f"was written by a newer advice-gym (format version {meta['version']})"
        )
    for key in ("architecture", "observation_space", "action_space"):
        if key not in meta:
            raise AdvisorFileError(path, f"has no {key!r} in its metadata")
    return tensors, meta


def _check_shape(path: Path, what: str, stored: tuple[int, ...], space: spaces.Box | None) -> None:
    if space is not None and tuple(space.shape) != tuple(stored):
        raise AdvisorFileError(
            path, f"its {what} shape is {tuple(stored)} but the environment's is {space.shape}"
        )
