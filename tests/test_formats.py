"""The advisor-format registry: specs from YAML and the CLI, names, options, light imports."""

from __future__ import annotations

import subprocess
import sys
import textwrap

import gymnasium as gym
import numpy as np
import pytest
from conftest import HOPPER_ACT, HOPPER_OBS, make_mlp

from adapters.cli.advisor_argument import parse_advisor_argument
from adapters.formats import (
    FORMATS,
    AdvisorFormat,
    AdvisorSpecError,
    load_advisor,
    load_library,
    register_format,
)
from advice_gym import CallableAdvisor, MLPAdvisor, RandomAdvisor, save_actor

onnx = pytest.importorskip("onnx")
pytest.importorskip("onnxruntime")

HOPPER = gym.make("Hopper-v5")
OBS, ACT = HOPPER.observation_space, HOPPER.action_space


def _onnx_tanh_policy(path, weight: np.ndarray, bias: np.ndarray) -> None:
    """A graph ``tanh(x @ weight + bias)`` with a dynamic batch, built without torch."""
    from onnx import TensorProto, helper, numpy_helper

    graph = helper.make_graph(
        [
            helper.make_node("Gemm", ["obs", "w", "b"], ["z"]),
            helper.make_node("Tanh", ["z"], ["action"]),
        ],
        "policy",
        [helper.make_tensor_value_info("obs", TensorProto.FLOAT, ["batch", weight.shape[0]])],
        [helper.make_tensor_value_info("action", TensorProto.FLOAT, ["batch", weight.shape[1]])],
        [
            numpy_helper.from_array(weight.astype(np.float32), "w"),
            numpy_helper.from_array(bias.astype(np.float32), "b"),
        ],
    )
    model = helper.make_model(graph, opset_imports=[helper.make_opsetid("", 17)])
    model.ir_version = 8
    onnx.save(model, str(path))


@pytest.fixture
def onnx_file(tmp_path):
    path = tmp_path / "hopper.onnx"
    # raw output tanh(0.5) in every dimension, whatever the observation
    _onnx_tanh_policy(path, np.zeros((HOPPER_OBS, HOPPER_ACT)), np.full(HOPPER_ACT, 0.5))
    return path


@pytest.fixture
def native_file(tmp_path):
    return save_actor(
        tmp_path / "hopper.safetensors",
        make_mlp("net", action_space=ACT),
        observation_space=OBS,
        action_space=ACT,
    )


def test_yaml_specs_say_what_the_python_api_can(tmp_path, onnx_file, native_file):
    torch = pytest.importorskip("torch")
    from advice_gym.algorithms import load_config

    net = torch.nn.Sequential(
        torch.nn.Linear(HOPPER_OBS, 16), torch.nn.Tanh(), torch.nn.Linear(16, 2 * HOPPER_ACT)
    )
    torch.save(net.state_dict(), tmp_path / "torchrl.pt")
    config = tmp_path / "run.yaml"
    config.write_text(
        textwrap.dedent(
            f"""
            advice:
              random_advisor: false
              advisors:
                - {{path: {onnx_file}, format: onnx, name: squashed,
                    options: {{squashed: true, low: -0.5, high: 0.5}}}}
                - {{path: {tmp_path / "torchrl.pt"}, format: torchrl,
                    options: {{kind: tanh_normal, low: [-0.2, -0.2, -0.2], high: 0.2}}}}
                - {{path: {native_file}}}
                - {{format: random}}
                - {{format: random, name: noise}}
            """
        )
    )
    specs = load_config(config).advice.advisors
    library = load_library([s.model_dump() for s in specs], OBS, ACT)
    assert [a.name for a in library] == ["squashed", "torchrl", "hopper", "random-1", "noise"]
    assert isinstance(library[2], MLPAdvisor) and isinstance(library[3], RandomAdvisor)
    from advice_gym.advisors.library import AdvisorLibrary

    advice, _ = AdvisorLibrary(library, ACT)(np.zeros((1, HOPPER_OBS)))
    np.testing.assert_allclose(advice[0, 0], 0.5 * np.tanh(0.5), rtol=1e-5)  # onto [-0.5, 0.5]
    assert np.all(np.abs(advice[0, 1]) <= 0.2 + 1e-6)  # TanhNormal's own bounds


def test_command_line_specs_parse_to_the_same_specs():
    assert parse_advisor_argument("a.zip:sb3") == {
        "path": "a.zip",
        "format": "sb3",
        "name": None,
        "options": {},
    }
    assert parse_advisor_argument("dir/a.safetensors")["format"] == "native"
    spec = parse_advisor_argument("m.pt:torchrl,kind=mlp,low=-2,name=arm")
    assert spec["options"] == {"kind": "mlp", "low": -2} and spec["name"] == "arm"
    assert parse_advisor_argument("random,name=r")["path"] is None


@pytest.mark.parametrize(
    ("call", "message"),
    [
        (lambda: parse_advisor_argument("x.zip:badfmt"), r"unknown format 'badfmt'.*native"),
        (lambda: parse_advisor_argument("x.zip:sb3,oops"), r"KEY=VALUE.*'oops'"),
        (
            lambda: load_advisor(
                "onnx", "x.onnx", observation_space=OBS, action_space=ACT, options={"squash": True}
            ),
            r"x.onnx: format 'onnx' has no option 'squash' \(its options: high, low, squashed\)",
        ),
        (
            lambda: load_advisor(
                "onnx",
                "x.onnx",
                observation_space=OBS,
                action_space=ACT,
                options={"squashed": "yes"},
            ),
            r"option 'squashed' must be bool, got 'yes'",
        ),
        (
            lambda: load_advisor(
                "torchrl",
                "x.pt",
                observation_space=OBS,
                action_space=ACT,
                options={"kind": "gaussian"},
            ),
            r"'kind' must be one of \['tanh_normal', 'mlp'\]",
        ),
        (
            lambda: load_advisor("native", None, observation_space=OBS, action_space=ACT),
            r"format 'native' needs a path",
        ),
        (
            lambda: load_advisor("random", "x.zip", observation_space=OBS, action_space=ACT),
            r"format 'random' takes no file",
        ),
    ],
)
def test_bad_specs_are_named(call, message):
    with pytest.raises(AdvisorSpecError, match=message):
        call()


def test_a_missing_file_is_named(tmp_path):
    from advice_gym import AdvisorFileError

    with pytest.raises(AdvisorFileError, match=r"missing.zip: does not exist"):
        load_advisor("sb3", tmp_path / "missing.zip", observation_space=OBS, action_space=ACT)


def test_files_with_one_stem_get_distinct_names(onnx_file, native_file):
    specs = [{"path": native_file}, {"path": onnx_file, "format": "onnx"}]
    names = [a.name for a in load_library(specs, OBS, ACT)]
    assert names == ["hopper.safetensors", "hopper.onnx"]


def test_clashing_names_say_how_to_rename(native_file):
    with pytest.raises(AdvisorSpecError, match=r"advisors 1 and 2 .*'hopper'.*name:"):
        load_library([{"path": native_file}, {"path": native_file, "name": "hopper"}], OBS, ACT)


def test_loading_an_onnx_advisor_imports_neither_torch_nor_pydantic(onnx_file):
    script = textwrap.dedent(
        f"""
        import sys
        import gymnasium as gym
        from adapters.formats import load_advisor
        env = gym.make("Hopper-v5")
        advisor = load_advisor("onnx", {str(onnx_file)!r}, observation_space=env.observation_space,
                               action_space=env.action_space, options={{"squashed": True}})
        advisor(env.reset(seed=0)[0][None])
        heavy = sorted({{"torch", "pydantic", "advice_gym.algorithms"}} & set(sys.modules))
        print(heavy)
        """
    )
    out = subprocess.run(
        [sys.executable, "-c", script], capture_output=True, text=True, check=True
    ).stdout
    assert out.strip() == "[]"


def test_a_new_format_is_one_registration():
    def constant(path, *, name, observation_space, action_space, value=0.0):
        return CallableAdvisor(
            lambda obs: np.full((len(obs), *action_space.shape), value), name=name
        )

    from adapters.formats import Option

    register_format(
        AdvisorFormat(
            "constant",
            constant,
            "a constant action",
            {"value": Option((float,), "")},
            needs_path=False,
        )
    )
    try:
        spec = parse_advisor_argument("constant,value=0.25")
        (advisor,) = load_library([spec], OBS, ACT)
        assert advisor.name == "constant-1"
        np.testing.assert_allclose(advisor(np.zeros((2, HOPPER_OBS))), 0.25)
        with pytest.raises(ValueError, match="already registered"):
            register_format(FORMATS["constant"])
    finally:
        del FORMATS["constant"]


def test_a_shipped_advisor_is_named_by_its_zoo_entry():
    from advice_gym import AdvisorFileError
    from advice_gym.zoo import load_zoo

    env = gym.make("Hopper-v5")
    spaces = {"observation_space": env.observation_space, "action_space": env.action_space}
    (library_advisor,) = load_library([{"format": "zoo", "path": "td3-HopperBigFoot"}], **spaces)
    (shipped,) = load_zoo("td3-HopperBigFoot")
    assert library_advisor.name == "td3-HopperBigFoot"
    obs = np.stack([env.reset(seed=s)[0] for s in range(4)])
    np.testing.assert_array_equal(library_advisor(obs), shipped(obs))
    with pytest.raises(AdvisorSpecError, match=r"td3-HopperHuge: the zoo has no such .*BigFoot"):
        load_advisor("zoo", "td3-HopperHuge", **spaces)
    with pytest.raises(AdvisorFileError, match=r"observation shape is \(17,\) but .* \(11,\)"):
        load_advisor("zoo", "td3-Walker2dBigFoot", **spaces)
