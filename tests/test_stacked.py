"""Seeds trained in one process: the stacked update against separate ones, and the driver."""

from __future__ import annotations

import copy
import csv
from pathlib import Path

import gymnasium as gym
import numpy as np
import pytest

torch = pytest.importorskip("torch")

from conftest import pendulum_config  # noqa: E402

from advice_gym import CallableAdvisor  # noqa: E402
from advice_gym.algorithms import TD3, Trainer, load_config  # noqa: E402
from advice_gym.algorithms.common.buffer import Batch  # noqa: E402
from advice_gym.algorithms.common.checkpoint import load_checkpoint  # noqa: E402
from advice_gym.algorithms.common.config import AgentConfig  # noqa: E402
from advice_gym.algorithms.stacked import StackedTD3  # noqa: E402
from advice_gym.algorithms.stacked_trainer import StackedTrainer, stackable  # noqa: E402

HOPPER_OBS, HOPPER_SPACE = 11, gym.spaces.Box(-1.0, 1.0, (3,), np.float32)
_ZERO = CallableAdvisor(lambda obs: np.zeros((len(obs), 3)), name="zero")


def _batch(rng: np.random.Generator, size: int = 64, advisors: int = 0) -> Batch:
    def advice() -> tuple[np.ndarray | None, np.ndarray | None]:
        if not advisors:
            return None, None
        valid = rng.random((size, advisors)) < 0.8  # some advice missing, as at episode ends
        return rng.uniform(-1, 1, (size, advisors, 3)).astype(np.float32), valid

    return Batch(
        rng.normal(size=(size, HOPPER_OBS)).astype(np.float32),
        rng.uniform(-1, 1, (size, 3)).astype(np.float32),
        rng.normal(size=size).astype(np.float32),
        rng.normal(size=(size, HOPPER_OBS)).astype(np.float32),
        (rng.random(size) < 0.1).astype(np.float32),
        *advice(),
        *advice(),
    )


def _learners(
    config: AgentConfig, seeds: int, make=None
) -> tuple[list[TD3], list[torch.Generator]]:
    agents, generators = [], []
    for seed in range(seeds):
        torch.manual_seed(seed)
        build = make or TD3
        agents.append(build(HOPPER_OBS, HOPPER_SPACE, config))
        generators.append(torch.Generator().manual_seed(100 + seed))
    return agents, generators


def _weights(agent: TD3) -> torch.Tensor:
    nets = [agent.actor, agent.critic, agent.actor_target, agent.critic_target]
    return torch.cat([p.detach().reshape(-1) for net in nets for p in net.parameters()])


@pytest.mark.parametrize("algorithm", ["ddpg", "td3"])
@pytest.mark.parametrize("max_grad_norm", [None, 0.5])
def test_a_stacked_update_is_each_seed_updated_alone(algorithm, max_grad_norm):
    config = AgentConfig(algorithm=algorithm, hidden_sizes=(32, 32), max_grad_norm=max_grad_norm)
    agents, generators = _learners(config, 3)
    rng = np.random.default_rng(0)
    batches = [[_batch(rng) for _ in range(3)] for _ in range(12)]
    _check_stack_against_single_learners(agents, generators, batches)


def _check_stack_against_single_learners(agents, generators, batches, abs_tolerance=1e-6):
    """Update a stack of ``agents`` and copies of them alone on the same batches (each copy
    drawing from its seed's stream); every metric and weight agrees to float rounding."""
    alone = [copy.deepcopy(a) for a in agents]
    streams = [torch.Generator().set_state(g.get_state()) for g in generators]
    stack = StackedTD3(agents, generators)
    for step in batches:
        stacked_metrics = stack.update(step)
    for seed, agent in enumerate(alone):
        for step in batches:
            torch.set_rng_state(streams[seed].get_state())  # the seed's random stream
            metrics = agent.update(step[seed])
            streams[seed].set_state(torch.get_rng_state())
        assert stacked_metrics[seed].keys() == metrics.keys()
        for name, value in metrics.items():
            assert stacked_metrics[seed][name] == pytest.approx(value, rel=1e-4, abs=abs_tolerance)
        probe = copy.deepcopy(agent)
        stack.copy_into(seed, probe)
        torch.testing.assert_close(_weights(probe), _weights(agent), rtol=0, atol=1e-5)
        assert probe.updates == agent.updates == len(batches)
        assert probe._members == agent._members  # IBRL's members drawn from the seed's stream
    return stack, alone


def _method_learner(name: str):
    """A learner factory and an agent configuration for each method's loss."""
    from advice_gym.algorithms.composed import A2T, RPL
    from advice_gym.algorithms.ibrl import IBRL, IBRLOptions
    from advice_gym.algorithms.jsrl import JSRL, JSRLOptions
    from advice_gym.algorithms.lea import LEAP, LEAV, LEAPOptions, LEAVOptions

    td3 = AgentConfig(algorithm="td3", hidden_sizes=(32, 32), max_grad_norm=0.5)
    return {
        "lea-v": (lambda *a: LEAV(*a), td3),
        "lea-v-soft": (lambda *a: LEAV(*a, options=LEAVOptions(temperature=0.3)), td3),
        "lea-p": (lambda *a: LEAP(*a, options=LEAPOptions(beta_a=2.0)), td3),
        "ibrl": (lambda *a: IBRL(*a, options=IBRLOptions()), td3),
        "ibrl-soft": (lambda *a: IBRL(*a, options=IBRLOptions(beta=10.0)), td3),
        "jsrl": (lambda *a: JSRL(*a, options=JSRLOptions(max_horizon=10)), td3),
        "rpl": (lambda *a: RPL(*a, advisors=[_ZERO]), td3),
        "a2t": (
            lambda *a: A2T(
                *a,
                advisors=[
                    _ZERO,
                    CallableAdvisor(lambda obs: np.ones((len(obs), 3)) / 2, name="other"),
                ],
            ),
            td3,
        ),
        "ensemble": (
            TD3,
            td3.model_copy(update={"n_critics": 4, "target_critics": 2, "critic_layer_norm": True}),
        ),
    }[name]


@pytest.mark.parametrize(
    "method",
    ["lea-v", "lea-v-soft", "lea-p", "ibrl", "ibrl-soft", "jsrl", "rpl", "a2t", "ensemble"],
)
def test_every_methods_stacked_update_is_each_seed_updated_alone(method):
    """One implementation of each method's loss serves one seed and a stack: a stacked seed
    follows its single learner to float rounding, random draws (target noise, IBRL's members,
    soft choices) and composed policies (RPL's residual, A2T's attention) included."""
    make, config = _method_learner(method)
    agents, generators = _learners(config, 3, make)
    rng = np.random.default_rng(0)
    batches = [[_batch(rng, advisors=2) for _ in range(3)] for _ in range(8)]
    stack, _ = _check_stack_against_single_learners(agents, generators, batches, 1e-5)
    if method.startswith("ibrl"):
        assert len({tuple(stack.members(s)) for s in range(3)}) > 1, "each seed draws its own"


def test_a_composed_policy_learns_in_the_stack():
    """RPL's residual and A2T's attention move in the stack as in their single learners (the
    residual starts at zero, so a test of the update alone could pass on untouched weights)."""
    make, config = _method_learner("a2t")
    agents, generators = _learners(config, 2, make)
    before = [_weights(a).clone() for a in agents]
    stack = StackedTD3(agents, generators)
    rng = np.random.default_rng(1)
    for _ in range(4):
        metrics = stack.update([_batch(rng, advisors=2) for _ in range(2)])
    assert {"attention_zero", "attention_other", "attention_base"} <= metrics[0].keys()
    for seed in range(2):
        probe = copy.deepcopy(agents[seed])
        stack.copy_into(seed, probe)
        assert not torch.equal(_weights(probe), before[seed])


def test_a_seed_copied_out_of_the_stack_continues_as_the_stack_would():
    config = AgentConfig(algorithm="td3", hidden_sizes=(32,))
    agents, generators = _learners(config, 2)
    stack = StackedTD3(agents, generators)
    rng = np.random.default_rng(1)
    for _ in range(5):
        stack.update([_batch(rng), _batch(rng)])
    out = copy.deepcopy(agents[1])
    stack.copy_into(1, out)  # networks, targets, Adam's moments and step count
    assert out.critic_optimizer.state, "Adam's state travels with the seed"
    later = [_batch(rng), _batch(rng)]
    torch.set_rng_state(generators[1].get_state())
    stack.update(later)
    out.update(later[1])
    check = copy.deepcopy(out)
    stack.copy_into(1, check)
    torch.testing.assert_close(_weights(out), _weights(check), rtol=0, atol=1e-6)
    rebuilt = StackedTD3([out], [torch.Generator()])  # and back into a stack of its own
    learner = rebuilt.learner
    assert learner.critic_optimizer.state[learner.critic.net.weights[0]]["exp_avg"].abs().sum() > 0


def _pendulum(tmp_path, seed: int, name: str, steps: int, **extra):
    folder = tmp_path / f"{name}{seed}"
    return pendulum_config(folder, "none", steps, seed=seed, checkpoint_every=500, **extra)


def test_stacked_seeds_act_as_their_single_runs_until_rounding_parts_them(tmp_path):
    stacked = StackedTrainer([_pendulum(tmp_path, s, "stacked", 560) for s in (0, 1)])
    stacked.run()
    for seed in (0, 1):
        alone = Trainer(_pendulum(tmp_path, seed, "alone", 560))
        alone.run()
        ours, theirs = stacked.seeds[seed].buffer, alone.buffer
        # the warm-up's random actions and the first noisy policy actions use the same draws
        np.testing.assert_array_equal(ours.actions[:500], theirs.actions[:500])
        np.testing.assert_allclose(ours.actions[500:560], theirs.actions[500:560], atol=1e-4)
        assert not np.allclose(ours.actions[500:560], 0.0)
        rows = list(csv.DictReader((tmp_path / f"stacked{seed}" / "metrics.csv").open()))
        assert [int(r["step"]) for r in rows] == [560]
        assert (tmp_path / f"stacked{seed}" / "student.safetensors").exists()


@pytest.mark.parametrize("method", ["lea-v", "ibrl", "jsrl", "rpl", "a2t"])
def test_stacked_seeds_of_a_method_with_advice_act_as_their_single_runs(tmp_path, method):
    from conftest import swing_up

    pd = CallableAdvisor(swing_up, name="pd")
    one = method in ("jsrl", "rpl")
    advisors = [pd] if one else [pd, CallableAdvisor(lambda o: -swing_up(o), "anti")]
    extra = {"advice.method": method, "agent.algorithm": "td3"}
    if method == "jsrl":
        extra["advice.options.max_horizon"] = 30
    configs = [_pendulum(tmp_path, s, "stacked", 540, **extra) for s in (0, 1)]
    stacked = StackedTrainer(configs, advisors)
    stacked.run()
    for seed in (0, 1):
        alone = Trainer(_pendulum(tmp_path, seed, "alone", 540, **extra), advisors)
        alone.run()
        ours, theirs = stacked.seeds[seed].buffer, alone.buffer
        np.testing.assert_array_equal(ours.actions[:500], theirs.actions[:500])
        # after the warm-up the advice chosen and the actions taken are the single run's
        np.testing.assert_allclose(ours.actions[500:520], theirs.actions[500:520], atol=1e-4)
        ours_rows = next(csv.DictReader((tmp_path / f"stacked{seed}" / "metrics.csv").open()))
        their_rows = next(csv.DictReader((tmp_path / f"alone{seed}" / "metrics.csv").open()))
        shares = [k for k in their_rows if k.startswith("acted_")]
        assert shares and all(ours_rows[k] == their_rows[k] for k in shares)


def test_a_stack_of_lea_v_seeds_resumes_exactly(tmp_path):
    """A stack continued from its seeds' checkpoints repeats the uninterrupted stack."""
    from conftest import swing_up

    advisors = [CallableAdvisor(swing_up, name="pd")]
    extra = {"advice.method": "lea-v", "eval_every": 400}
    StackedTrainer([_pendulum(tmp_path, s, "parts", 800, **extra) for s in (0, 1)], advisors).run()
    continued = StackedTrainer(
        [_pendulum(tmp_path, s, "parts", 1200, **extra) for s in (0, 1)], advisors
    ).run()
    whole = StackedTrainer(
        [_pendulum(tmp_path, s, "whole", 1200, **extra) for s in (0, 1)], advisors
    ).run()
    for seed in (0, 1):
        assert continued[seed].steps == whole[seed].steps == 1200
        # each seed's folder is a single run's: its done record, its configuration
        assert (tmp_path / f"parts{seed}" / "config.yaml").exists()
        single = Trainer(_pendulum(tmp_path, seed, "parts", 1200, **extra), advisors).run()
        assert single.already_complete and single.final_return == continued[seed].final_return
        parts = list(csv.DictReader((tmp_path / f"parts{seed}" / "metrics.csv").open()))
        once = list(csv.DictReader((tmp_path / f"whole{seed}" / "metrics.csv").open()))
        assert [r["step"] for r in parts] == [r["step"] for r in once] == ["400", "800", "1200"]
        for a, b in zip(parts, once, strict=True):
            assert {k: v for k, v in a.items() if k != "steps_per_s"} == {
                k: v for k, v in b.items() if k != "steps_per_s"
            }


@pytest.mark.slow
def test_stacked_seeds_learn_pendulum(tmp_path):
    results = StackedTrainer([_pendulum(tmp_path, s, "stacked", 5000) for s in (0, 1)]).run()
    for result in results:
        assert result.final_return > -400.0  # a random policy scores about -1200


def test_a_stack_stopped_at_different_steps_continues_each_seed_alone(tmp_path):
    configs = [_pendulum(tmp_path, s, "run", 1500) for s in (0, 1)]
    for seed, stop in ((0, 700), (1, 1300)):  # "crashes" after checkpoints at 600 and 1200
        Trainer(configs[seed]).run(stop_after_steps=stop)
    saved = [
        load_checkpoint(Path(c.out_dir) / "checkpoint.pt")["counters"]["step"] for c in configs
    ]
    assert saved == [600, 1200]
    results = StackedTrainer(configs).run()
    for seed, result in enumerate(results):
        uninterrupted = Trainer(_pendulum(tmp_path, seed, "whole", 1500)).run()
        assert result.steps == 1500
        assert result.final_return == uninterrupted.final_return


@pytest.mark.parametrize(
    ("change", "message"),
    [
        ({"agent.batch_size": 32}, "may differ only in seed and out_dir"),
        ({"out_dir": "same"}, "one out_dir each"),
        ({"max_episodes": 10}, "lockstep"),
    ],
)
def test_what_cannot_be_stacked_is_refused(tmp_path, change, message):
    first = _pendulum(tmp_path, 0, "a", 1000)
    second = _pendulum(tmp_path, 1, "b", 1000)
    if "out_dir" in change:
        first = first.model_copy(update={"out_dir": tmp_path / "same"})
        second = second.model_copy(update={"out_dir": tmp_path / "same"})
    elif "advice.method" in change or "max_episodes" in change:
        first = _pendulum(tmp_path, 0, "a", 1000, **change)
        second = _pendulum(tmp_path, 1, "b", 1000, **change)
    else:
        second = _pendulum(tmp_path, 1, "b", 1000, **change)
    advisors = [CallableAdvisor(lambda o: np.zeros((len(o), 1)), name="zero")]
    with pytest.raises(ValueError, match=message):
        StackedTrainer([first, second], advisors)


def test_stackable_names_the_methods_that_cannot():
    finetune = {"advice.method": "finetune", "advice.options.advisor": "expert"}
    assert stackable(load_config(overrides=finetune)) is None
    for method in ("lea-v", "lea-p", "ibrl", "jsrl", "none", "rpl", "a2t"):
        assert stackable(load_config(overrides={"advice.method": method})) is None
    reason = stackable(load_config(overrides={"max_episodes": 20}))
    assert reason is not None and "lockstep" in reason
