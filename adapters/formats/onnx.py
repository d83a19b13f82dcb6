"""Advisors from ONNX policy graphs, run with ONNX Runtime.

Any graph with one input (the observation batch) and one output (the action batch) will do.
Names and shapes are read from the graph and checked against the env's spaces. For the
actor of a TD3 or SAC model exported as Stable-Baselines3 documents (output in ``[-1, 1]``),
pass ``squashed=True``: the advisor then declares ``Box(-1, 1)``, mapped onto the source
task's bounds (``source_action_space``, by default the env's). Normalisation statistics are not
part of such graphs: pass them as ``observation_transform``.
"""

from __future__ import annotations

from collections.abc import Callable
from pathlib import Path
from typing import Any

import numpy as np
from gymnasium import spaces
from numpy.typing import NDArray

from adapters._optional import require
from adapters.formats.bounds import BOUND_OPTION, bounds_box
from adapters.formats.registry import AdvisorFormat, Option, register_format
from advice_gym.errors import AdvisorFileError

__all__ = ["OnnxAdvisor"]

_FLOAT_TYPES = {
    "tensor(float)": np.float32,
    "tensor(double)": np.float64,
    "tensor(float16)": np.float16,
}


class OnnxAdvisor:
    """An advisor backed by an ONNX Runtime session.

    Args:
        path: the ``.onnx`` file.
        observation_space: the env's observation space.
        action_space: the env's action space.
        name: the advisor's name (default: the file's stem).
        squashed: the graph outputs actions in ``[-1, 1]`` (SB3's TD3/SAC export).
        source_action_space: the action bounds of the task the graph was trained on (see
            `advice_gym.advisors.library` for what advice means); default: the env's.
        observation_transform: applied to the observation batch first.
        threads: ONNX Runtime intra-op threads (1 keeps it off the env's cores).

    Raises:
        AdvisorFileError: not an ONNX model, not one input and one output, or shapes that do
            not match the env's spaces.
    """

    def __init__(
        self,
        path: str | Path,
        *,
        observation_space: spaces.Box,
        action_space: spaces.Box,
        name: str | None = None,
        squashed: bool = False,
        source_action_space: spaces.Box | None = None,
        observation_transform: Callable[[Any], Any] | None = None,
        threads: int = 1,
    ) -> None:
        ort = require("onnxruntime", "onnx", "Loading ONNX advisors")
        self.path = Path(path)
        if not self.path.is_file():
            raise AdvisorFileError(self.path, "does not exist")
        options = ort.SessionOptions()
        options.intra_op_num_threads = threads
        options.inter_op_num_threads = 1
        try:
            self._session = ort.InferenceSession(
                str(self.path), options, providers=["CPUExecutionProvider"]
            )
        except Exception as exc:
            raise AdvisorFileError(self.path, f"is not a loadable ONNX model ({exc})") from exc
        inputs, outputs = self._session.get_inputs(), self._session.get_outputs()
        if len(inputs) != 1 or len(outputs) != 1:
            raise AdvisorFileError(
                self.path,
                f"has {len(inputs)} inputs {[i.name for i in inputs]} and "
                f"{len(outputs)} outputs {[o.name for o in outputs]}; a policy graph needs "
                "exactly one of each",
            )
        self.input_name, self.output_name = inputs[0].name, outputs[0].name
        if inputs[0].type not in _FLOAT_TYPES:
            raise AdvisorFileError(
                self.path, f"input {self.input_name!r} is {inputs[0].type}, expected a float tensor"
            )
        self._input_dtype = _FLOAT_TYPES[inputs[0].type]
        _check_dims(
            self.path, f"input {self.input_name!r}", inputs[0].shape, observation_space.shape
        )
        _check_dims(self.path, f"output {self.output_name!r}", outputs[0].shape, action_space.shape)
        self._fixed_batch = inputs[0].shape[0] if isinstance(inputs[0].shape[0], int) else None
        self._name = name or self.path.stem
        self.action_space = spaces.Box(-1.0, 1.0, action_space.shape) if squashed else None
        self.source_action_space = source_action_space
        self.observation_transform = observation_transform

    @property
    def name(self) -> str:
        """The advisor's name."""
        return self._name

    def __call__(self, observations: Any) -> NDArray[Any]:
        """Run the graph on the batch (row by row if the graph has a fixed batch of 1)."""
        if self.observation_transform is not None:
            observations = self.observation_transform(observations)
        batch = np.asarray(observations, dtype=self._input_dtype)
        if self._fixed_batch == 1 and batch.shape[0] != 1:
            return np.concatenate([self(row[None]) for row in batch])
        (out,) = self._session.run([self.output_name], {self.input_name: batch})
        return np.asarray(out)

    def __repr__(self) -> str:
        return f"OnnxAdvisor(name={self._name!r}, path={str(self.path)!r})"


def _check_dims(path: Path, what: str, declared: list[Any], expected: tuple[int, ...]) -> None:
    """Check a graph's ``[batch, *dims]`` against a space shape (symbolic dims pass)."""
    if len(declared) != 1 + len(expected):
        raise AdvisorFileError(
            path, f"{what} has shape {declared}; expected [batch, {', '.join(map(str, expected))}]"
        )
    for got, want in zip(declared[1:], expected, strict=True):
        if isinstance(got, int) and got != want:
            raise AdvisorFileError(
                path,
                f"{what} has shape {declared}, but the environment needs "
                f"[batch, {', '.join(map(str, expected))}]",
            )
    if isinstance(declared[0], int) and declared[0] != 1:
        raise AdvisorFileError(
            path, f"{what} has a fixed batch size {declared[0]}; use 1 or dynamic"
        )


def _load_onnx(path: Path, *, low: Any = None, high: Any = None, **kwargs: Any) -> OnnxAdvisor:
    given = low is not None or high is not None
    source = bounds_box(kwargs["action_space"], low, high) if given else None
    return OnnxAdvisor(path, source_action_space=source, **kwargs)


register_format(
    AdvisorFormat(
        "onnx",
        _load_onnx,
        "ONNX policy graphs (one input, one output), run with ONNX Runtime",
        {
            "squashed": Option((bool,), "the graph outputs actions in [-1, 1]", False),
            "low": BOUND_OPTION,
            "high": BOUND_OPTION,
        },
    )
)
