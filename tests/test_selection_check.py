"""The selection check: replays from a simulator state, and the hit rate of a critic whose
ranking is known."""

from __future__ import annotations

import gymnasium as gym
import numpy as np
import pytest

pytest.importorskip("torch")
pytest.importorskip("mujoco")

from conftest import experiment_script, trained_hopper_run

from advice_gym import CallableAdvisor, GuidedEnv
from advice_gym.algorithms import TD3, AgentConfig
from advice_gym.algorithms.selection_check import check_selection, replayed_return


def test_a_replay_from_a_saved_state_returns_what_the_trajectory_itself_returned():
    live, sim = gym.make("Hopper-v5").unwrapped, gym.make("Hopper-v5").unwrapped
    obs, _ = live.reset(seed=3)
    sim.reset(seed=99)  # another start: the replay's state is set, not reset
    push, hold = np.array([0.4, -0.3, 0.2]), np.zeros(3)
    for _ in range(7):
        obs, *_ = live.step(push)
    state = (live.data.qpos.copy(), live.data.qvel.copy())
    expected, discount = 0.0, 1.0
    for t in range(20):  # push for 3 steps, then hold
        _, reward, terminated, _, _ = live.step(push if t < 3 else hold)
        expected += discount * float(reward)
        discount *= 0.9
        if terminated:
            break
    got = replayed_return(
        sim, state, obs, lambda o, t: push, lambda o: hold, commitment=3, horizon=20, gamma=0.9
    )
    assert got == pytest.approx(expected, rel=1e-9)


def _agent_and_env() -> tuple[TD3, GuidedEnv]:
    env = gym.make("Hopper-v5")
    advisors = [
        CallableAdvisor(lambda o: np.full((len(o), 3), 0.8), name="push"),
        CallableAdvisor(lambda o: np.full((len(o), 3), -0.8), name="pull"),
    ]
    guided = GuidedEnv(env, advisors, commitment=1, random_advisor=False)
    agent = TD3(11, env.action_space, AgentConfig(algorithm="td3", hidden_sizes=(16,)))
    return agent, guided


@pytest.mark.parametrize("sign, hit_rate", [(1.0, 1.0), (-1.0, 0.0)])
def test_an_oracle_critic_always_hits_and_its_opposite_never(sign, hit_rate):
    """The critic is replaced by the replays themselves (an oracle) or their negation: the
    check must find every choice right, or every choice wrong with the whole gain lost."""
    agent, guided = _agent_and_env()
    oracle_sim = gym.make("Hopper-v5").unwrapped
    oracle_sim.reset(seed=0)
    commitment, horizon = 4, 30

    def values(states: np.ndarray, candidates: np.ndarray, which: str) -> np.ndarray:
        data = guided.unwrapped.data
        state, obs = (data.qpos.copy(), data.qvel.copy()), states[0]
        out = []
        for k, action in enumerate(candidates):
            advisor = k < len(candidates) - 1
            out.append(
                replayed_return(
                    oracle_sim,
                    state,
                    obs,
                    lambda o, t, a=action, adv=advisor: a if (adv or t == 0) else agent.act(o),
                    agent.act,
                    commitment=commitment if advisor else 1,
                    horizon=horizon,
                    gamma=agent.config.gamma,
                )
            )
        return sign * np.array(out, dtype=np.float32)

    agent.first_critic_values = values  # type: ignore[method-assign]
    sim = gym.make("Hopper-v5").unwrapped
    check = check_selection(
        agent, guided, sim, episodes=2, seed=0, every=5, commitment=commitment, horizon=horizon
    )
    assert check.states >= 4 and check.names == ("push", "pull", "student")
    assert check.hit_rate == pytest.approx(hit_rate)
    assert check.agreement == {"push": pytest.approx(hit_rate), "pull": pytest.approx(hit_rate)}
    assert sum(check.chosen.values()) == pytest.approx(1.0)
    assert check.possible >= 0.0 and check.regret >= 0.0
    assert check.possible - check.regret == pytest.approx(check.gained, abs=1e-9)
    if sign > 0:
        assert check.regret == pytest.approx(0.0, abs=1e-4)
        assert check.chosen == check.best
    else:  # the worst candidate each time: the gain is below zero whenever choices differ
        assert check.gained < 0.0 < check.possible
    for name in check.names:  # the oracle's value is the measured one (float32 rounding)
        assert sign * check.critic[name] == pytest.approx(check.measured[name], rel=1e-5)


def test_an_ibrl_learner_is_checked_by_its_own_rule():
    """IBRL chooses with the minimum of its target critic's drawn members and offers its
    online actor's action: the check's critic values are those, computed here member by
    member, and they rank the candidates as IBRL's own choice does."""
    import torch

    from advice_gym.algorithms.ibrl import IBRL, IBRLOptions
    from advice_gym.algorithms.selection_check import _score_state

    _, guided = _agent_and_env()
    config = AgentConfig(algorithm="td3", hidden_sizes=(16,))
    agent = IBRL(11, guided.action_space, config, options=IBRLOptions(ensemble=3))
    torch.manual_seed(0)
    for net in (agent.actor, agent.critic_target):  # apart from each other and from online
        for parameter in net.parameters():
            parameter.data.normal_(0.0, 0.5)
    agent._members = [0, 2]
    obs, info = guided.reset(seed=1)
    sim = gym.make("Hopper-v5").unwrapped
    sim.reset(seed=0)
    critic, measured = _score_state(
        agent, guided, sim, obs, info, commitment=1, horizon=5, which="target"
    )
    student = agent.policy_mean(obs, "online")
    assert not np.allclose(student, agent.policy_mean(obs, "target"))
    expected = []
    for action in (np.full(3, 0.8), np.full(3, -0.8), student):
        row = torch.as_tensor(np.concatenate([obs, action]), dtype=torch.float32)[None]
        with torch.no_grad():
            expected.append(min(float(agent.critic_target.q[m](row)[0, 0]) for m in (0, 2)))
    np.testing.assert_allclose(critic, expected, rtol=1e-5)
    advice = np.asarray(info["advice"])
    choice = agent.choose(obs, advice, np.ones(2, bool), student, None)
    assert choice == int(np.argmax(critic)) and np.isfinite(measured).all()


def test_the_script_checks_a_trained_run_from_its_folder_and_leaves_the_folder_as_it_was(
    tmp_path, capsys
):
    out = tmp_path / "lea-v" / "seed0"
    trained_hopper_run(out)
    before = {p.name: p.stat().st_mtime_ns for p in out.iterdir()}
    script = experiment_script("selection_check")
    script.main([str(out), "--episodes", "1", "--every", "20"])
    header, rule, row = capsys.readouterr().out.strip().splitlines()
    assert header.startswith("| run | states | hit rate |") and rule.startswith("|---|")
    assert "agreement: ddpg-Hopper-strong" in header and "agreement: random" in header
    cells = [c.strip() for c in row.split("|")[1:-1]]
    assert cells[0] == str(out) and int(cells[1]) >= 1 and 0.0 <= float(cells[2]) <= 1.0
    assert {p.name: p.stat().st_mtime_ns for p in out.iterdir()} == before


def test_the_script_ends_on_a_run_that_chooses_no_advice_with_one_line(tmp_path, capsys):
    out = tmp_path / "td3" / "seed0"
    trained_hopper_run(out, steps=200, **{"advice.method": "none", "advice.advisors": []})
    script = experiment_script("selection_check")
    with pytest.raises(SystemExit) as exit:
        script.main([str(out)])
    assert exit.value.code == 2
    (line,) = capsys.readouterr().err.strip().splitlines()
    assert line == f"selection_check.py: error: {out}: its method (none) chooses no advice"
