"""MLPAdvisor and MLPStack: numbers against a torch reference, stacking, validation."""

from __future__ import annotations

import numpy as np
import pytest
from conftest import make_mlp

from advice_gym import MLPAdvisor, Normalize
from advice_gym.advisors.mlp import ACTIVATIONS, MLPStack

torch = pytest.importorskip("torch")


def _torch_copy(advisor: MLPAdvisor) -> torch.nn.Sequential:
    acts = {
        "relu": torch.nn.ReLU,
        "tanh": torch.nn.Tanh,
        "identity": torch.nn.Identity,
        "elu": torch.nn.ELU,
        "sigmoid": torch.nn.Sigmoid,
    }
    layers: list[torch.nn.Module] = []
    for i, (w, b) in enumerate(zip(advisor.weights, advisor.biases, strict=True)):
        linear = torch.nn.Linear(*w.shape)
        linear.weight.data = torch.from_numpy(w.T.copy())
        linear.bias.data = torch.from_numpy(b.copy())
        last = i == len(advisor.weights) - 1
        layers += [linear, acts[advisor.output_activation if last else advisor.activation]()]
    return torch.nn.Sequential(*layers)


@pytest.mark.parametrize("activation", sorted(ACTIVATIONS))
def test_mlp_matches_torch(activation):
    advisor = make_mlp("m", sizes=(11, 64, 64, 3), activation=activation)
    obs = np.random.default_rng(1).normal(size=(16, 11))
    with torch.no_grad():
        expected = _torch_copy(advisor)(torch.as_tensor(obs, dtype=torch.float32)).numpy()
    np.testing.assert_allclose(advisor(obs), expected, rtol=1e-5, atol=1e-6)


@pytest.mark.parametrize("batch", [1, 7])
def test_stack_equals_members_one_by_one(batch):
    obs = np.random.default_rng(2).normal(size=(batch, 11))
    plain = [make_mlp(f"m{i}", seed=i) for i in range(3)]
    normalised = [
        make_mlp("n0", seed=4, observation_transform=Normalize(np.ones(11), np.full(11, 4.0))),
        make_mlp("n1", seed=5),
        make_mlp(
            "n2", seed=6, observation_transform=Normalize(np.zeros(11), np.ones(11), clip=0.5)
        ),
    ]
    custom = [make_mlp("c0", seed=7, observation_transform=lambda o: 2 * o), make_mlp("c1", seed=8)]
    for members in (plain, normalised, custom):
        stacked = MLPStack(members)(obs)
        assert stacked.shape == (len(members), batch, 3)
        for k, member in enumerate(members):
            np.testing.assert_allclose(stacked[k], member(obs), rtol=1e-5, atol=1e-6)


def test_stack_rejects_mixed_signatures_and_wrong_inputs():
    with pytest.raises(ValueError, match="signature"):
        MLPStack([make_mlp("a"), make_mlp("b", sizes=(11, 8, 3))])
    with pytest.raises(ValueError, match="at least one"):
        MLPStack([])
    with pytest.raises(ValueError, match="5 features"):
        MLPStack([make_mlp("a")])(np.zeros((1, 5)))


@pytest.mark.parametrize(
    ("weights", "biases", "kwargs", "message"),
    [
        ([], [], {}, "at least one"),
        ([np.zeros((3, 4))], [np.zeros(3)], {}, r"bias shape \(3,\)"),
        ([np.zeros((3, 4)), np.zeros((5, 2))], [np.zeros(4), np.zeros(2)], {}, "takes 5 inputs"),
        ([np.full((2, 2), np.nan)], [np.zeros(2)], {}, "non-finite"),
        ([np.zeros((2, 2))], [np.zeros(2)], {"activation": "gelu"}, "unknown activation 'gelu'"),
        ([np.zeros((2, 2))], [np.zeros(2)], {"name": ""}, "non-empty"),
    ],
)
def test_mlp_validates_its_parameters(weights, biases, kwargs, message):
    kwargs = {"name": "bad", **kwargs}
    with pytest.raises(ValueError, match=message):
        MLPAdvisor(weights, biases, **kwargs)
