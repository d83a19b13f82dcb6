"""The gate on whole advisors: the worth of a segment by hand, closing and reopening, probes,
checkpoints, and a run that gates."""

from __future__ import annotations

import csv

import numpy as np
import pytest

pytest.importorskip("torch")

from conftest import experiment_script, pendulum_config, trained_hopper_run

from advice_gym import AGENT, CallableAdvisor
from advice_gym.algorithms import ConfigError, Trainer, load_config
from advice_gym.algorithms.common.config import GateConfig
from advice_gym.algorithms.gate import AdvisorGate
from advice_gym.algorithms.methods import resolve


def _gate(**settings: float) -> AdvisorGate:
    config = GateConfig(**{"window": 20, "min_segments": 3, "probe": 0.0, **settings})
    return AdvisorGate(["a", "b"], config, 0.5, value=lambda states: states[:, 0])


def _segments(gate: AdvisorGate, actor: int, rewards: list[float]) -> None:
    """One-step segments from s = [0] that end the episode, each with its reward."""
    for reward in rewards:
        gate.observe(
            np.zeros(1),
            actor,
            reward,
            np.zeros(1),
            terminated=True,
            truncated=False,
            student_steps=1,
        )


def test_a_segments_worth_is_its_discounted_return_plus_the_tail_less_the_start_value():
    gate = _gate()
    s = [np.array([1.0]), np.array([2.0]), np.array([4.0])]
    gate.observe(s[0], 0, 1.0, s[1], terminated=False, truncated=False, student_steps=5)
    gate.observe(s[1], 0, 2.0, s[2], terminated=False, truncated=False, student_steps=5)
    gate.observe(s[2], AGENT, 0.0, s[2], terminated=False, truncated=False, student_steps=5)
    # advisor a: 1 + 0.5 * 2 + 0.5^2 * V(s_end = 4) - V(s_start = 1) = 2 + 1 - 1
    assert list(gate.worths[0]) == [2.0]
    # a terminal end has no tail; truncation keeps it
    gate.observe(s[2], 1, 3.0, s[0], terminated=True, truncated=False, student_steps=5)
    gate.observe(s[2], 1, 3.0, s[0], terminated=False, truncated=True, student_steps=5)
    # the student's step from s = 4, closed where b takes over (s = 4): 0 + 0.5 * 4 - 4
    assert list(gate.worths[2]) == [-2.0]
    assert list(gate.worths[1]) == [3.0 - 4.0, 3.0 + 0.5 * 1.0 - 4.0]


def test_the_student_segments_last_c_steps():
    gate = _gate()
    for _ in range(5):
        gate.observe(
            np.zeros(1), AGENT, 1.0, np.zeros(1), terminated=False, truncated=False, student_steps=2
        )
    assert list(gate.worths[2]) == [1.5, 1.5]  # two closed segments of 1 + 0.5; one still open


def test_an_advisor_is_closed_below_the_students_interval_and_reopened_when_it_recovers():
    gate = _gate()
    _segments(gate, AGENT, [0.0, 0.1, -0.1, 0.05])
    _segments(gate, 0, [-1.0, -1.1, -0.9])
    _segments(gate, 1, [0.0, 0.2, -0.2])
    assert gate.open_mask().tolist() == [False, True]
    assert gate.worth(0).interval(1.96)[1] < gate.worth(AGENT).interval(1.96)[0]
    _segments(gate, 0, [1.0] * 8)  # probed segments that pay: the interval moves up
    assert gate.open_mask().tolist() == [True, True]


def test_the_metrics_hold_the_inputs_of_the_decision():
    gate = _gate()
    _segments(gate, AGENT, [0.0, 0.1, -0.1, 0.05])
    _segments(gate, 0, [-1.0, -1.1, -0.9])
    _segments(gate, 1, [0.0, 0.2])  # two segments: an interval, too few to judge
    row = gate.window_metrics(steps=9)
    assert row["gate_segments_a"] == 3 and row["gate_segments_b"] == 2
    assert row["gate_segments_student"] == 4
    # by hand: a's worths -1, -1.1, -0.9 (V = 0 at s = [0]): mean -1, sd 0.1, se 0.1 / sqrt 3
    assert row["gate_upper_a"] == pytest.approx(-1.0 + 1.96 * 0.1 / np.sqrt(3), abs=1e-4)
    student = np.array([0.0, 0.1, -0.1, 0.05])
    low = student.mean() - 1.96 * student.std(ddof=1) / 2
    assert row["gate_lower_student"] == pytest.approx(low, abs=1e-4)
    # the rule, from the logged columns alone, gives the gate's own mask
    rule = [
        not (
            row[f"gate_segments_{n}"] >= 3
            and row["gate_segments_student"] >= 3
            and row[f"gate_upper_{n}"] < row["gate_lower_student"]
        )
        for n in ("a", "b")
    ]
    assert rule == gate.open_mask().tolist() == [False, True]


def test_too_few_segments_never_close_an_advisor():
    gate = _gate(min_segments=5)
    _segments(gate, AGENT, [0.0, 0.1, -0.1, 0.05, 0.0])
    _segments(gate, 0, [-5.0] * 4)
    assert gate.open_mask().tolist() == [True, True]
    _segments(gate, 0, [-5.0])
    assert gate.open_mask().tolist() == [False, True]


def test_a_closed_advisor_is_offered_with_the_probe_probability():
    closed = _gate(probe=0.25)
    _segments(closed, AGENT, [0.0, 0.1, -0.1, 0.05])
    _segments(closed, 0, [-1.0, -1.1, -0.9])
    rng = np.random.default_rng(0)
    offers = np.array([closed.offered(np.array([True, True]), rng) for _ in range(4000)])
    assert offers[:, 1].all()
    assert abs(offers[:, 0].mean() - 0.25) < 0.03
    assert not closed.offered(np.array([False, True]), rng)[0]  # an invalid one never
    info = {"advice_valid": np.array([True, True]), "advice": np.zeros((2, 1))}
    assert closed.masked_info(info, rng) is not info


def test_the_guided_evaluation_is_offered_only_open_advisors_without_probes():
    closed = _gate(probe=1.0)  # a consultation would always probe the closed advisor
    _segments(closed, AGENT, [0.0, 0.1, -0.1, 0.05])
    _segments(closed, 0, [-1.0, -1.1, -0.9])
    info = {"advice_valid": np.array([True, True]), "advice": np.ones((2, 1))}
    offered = closed.evaluation_info(info)
    assert offered["advice_valid"].tolist() == [False, True]
    assert offered["advice"] is info["advice"] and info["advice_valid"].all()  # a copy
    assert closed.evaluation_info({**info, "advice_valid": np.array([True, False])})[
        "advice_valid"
    ].tolist() == [False, False]
    assert _gate().evaluation_info(info)["advice_valid"].tolist() == [True, True]


def test_the_state_dict_restores_the_gate_exactly():
    gate = _gate()
    _segments(gate, AGENT, [0.0, 0.1, -0.1, 0.05])
    _segments(gate, 0, [-1.0, -1.1, -0.9])
    gate.observe(np.ones(1), 1, 0.5, np.ones(1), terminated=False, truncated=False, student_steps=1)
    copy = _gate()
    copy.load_state_dict(gate.state_dict())
    for g in (gate, copy):
        g.observe(
            np.ones(1), AGENT, 0.2, np.zeros(1), terminated=True, truncated=False, student_steps=1
        )
    assert [list(d) for d in copy.worths] == [list(d) for d in gate.worths]
    assert copy.open_mask().tolist() == gate.open_mask().tolist()
    assert copy.window_metrics(10) == gate.window_metrics(10)


def test_the_gate_serves_only_methods_that_select_advice():
    with pytest.raises(ConfigError, match=r"advice\.gate: method 'rpl' selects no advice"):
        resolve(load_config(overrides={"advice.method": "rpl", "advice.gate": {}}).advice)
    with pytest.raises(ConfigError, match=r"advice\.gate: method 'jsrl' selects no advice"):
        resolve(load_config(overrides={"advice.method": "jsrl", "advice.gate": {}}).advice)
    assert resolve(load_config(overrides={"advice.gate": {"probe": 0.5}}).advice).name == "lea-v"


def _run(tmp_path, name, steps=1200, stop=None, **gate):
    push = CallableAdvisor(lambda obs: np.full((len(obs), 1), 2.0), name="push")
    config = pendulum_config(
        tmp_path / name,
        "lea-v",
        steps=steps,
        **{
            "eval_every": 400,
            "eval_episodes": 1,
            "checkpoint_every": 200,
            "agent.warmup_steps": 200,
            "agent.hidden_sizes": [16],
            "advice.reuse_prob": 1.0,
            "advice.commitment": 2,
            **({"advice.gate": gate} if gate else {}),
        },
    )
    trainer = Trainer(config, [push])
    trainer.run(stop_after_steps=stop)
    return list(csv.DictReader((tmp_path / name / "metrics.csv").open()))


def test_a_gate_that_never_closes_changes_nothing_but_its_columns(tmp_path):
    plain = _run(tmp_path, "plain")
    never = _run(tmp_path, "never", z=1e9, min_segments=2)
    for a, b in zip(plain, never, strict=True):
        assert float(b["gated_push"]) == 0.0 and float(b["gated_random"]) == 0.0
        kept = {k: v for k, v in b.items() if not k.startswith(("gate", "worth_"))}
        assert {k: v for k, v in a.items() if k != "steps_per_s"} == {
            k: v for k, v in kept.items() if k != "steps_per_s"
        }


def test_a_gating_run_records_when_its_advisors_were_closed_and_resumes_exactly(tmp_path):
    gate = {"z": 0.01, "min_segments": 2, "window": 10, "probe": 0.2}
    straight = _run(tmp_path, "straight", **gate)
    assert "worth_push" in straight[-1] and "worth_random" in straight[-1]
    assert int(straight[-1]["gate_segments_student"]) == 10  # a full window
    gated = [float(r["gated_push"]) + float(r["gated_random"]) for r in straight]
    assert all(0.0 <= g <= 2.0 for g in gated) and sum(gated) > 0.0
    _run(tmp_path, "resumed", stop=700, **gate)
    resumed = _run(tmp_path, "resumed", **gate)
    for a, b in zip(straight, resumed, strict=True):
        assert {k: v for k, v in a.items() if k != "steps_per_s"} == {
            k: v for k, v in b.items() if k != "steps_per_s"
        }


def test_the_run_report_draws_when_each_advisor_was_gated(tmp_path):
    pytest.importorskip("matplotlib")
    from adapters.cli import main

    rows = _run(tmp_path, "gated", steps=800, z=0.01, min_segments=2, window=10, probe=0.2)
    assert main(["report", str(tmp_path / "gated")]) == 0
    report = (tmp_path / "gated" / "report.md").read_text()
    assert "| gated: push | gated: random |" in report
    last = rows[-1]
    shown = f"{float(last['gated_push']):.2f} | {float(last['gated_random']):.2f}"
    assert f"{float(last['acted_student']):.2f} | {shown} |" in report
    assert (tmp_path / "gated" / "usage.png").read_bytes()[:4] == b"\x89PNG"


def test_the_gate_check_script_reads_a_trained_runs_decision_and_leaves_its_folder(
    tmp_path, capsys
):
    pytest.importorskip("mujoco")
    from advice_gym.algorithms.common.checkpoint import load_checkpoint

    out = tmp_path / "gated" / "seed0"
    gate = {"z": 0.01, "min_segments": 2, "window": 10, "probe": 0.2}
    overrides = {"advice.reuse_prob": 1.0, "advice.commitment": 2, "advice.gate": gate}
    trained_hopper_run(out, steps=600, **overrides)
    before = {p.name: p.stat().st_mtime_ns for p in out.iterdir()}
    script = experiment_script("gate_check")
    script.main([str(out)])
    header, rule, *lines = capsys.readouterr().out.strip().splitlines()
    assert header.startswith("| run | step | actor | segments |") and rule.startswith("|---|")
    cells = [[c.strip() for c in line.split("|")[2:-1]] for line in lines]  # from the step on
    saved_step = int(load_checkpoint(out / "checkpoint.pt")["counters"]["step"])
    assert [int(c[0]) for c in cells] == [saved_step] * 3 and 400 < saved_step <= 600
    assert [c[1] for c in cells] == ["ddpg-Hopper-strong", "random", "student"]
    saved = load_checkpoint(out / "checkpoint.pt")["gate"]  # the final checkpoint, by hand
    worths = [np.asarray(w, dtype=np.float64) for w in saved["worths"]]
    assert [int(c[2]) for c in cells] == [len(w) for w in worths]
    for row, w in zip(cells, worths, strict=True):
        assert float(row[3]) == pytest.approx(w.mean(), abs=0.006)
        assert float(row[4]) == pytest.approx(w.std(ddof=1), abs=0.006)
    student = worths[-1]
    for row, w, is_open in zip(cells[:2], worths[:2], np.asarray(saved["open"]), strict=True):
        assert row[8].split()[0] == ("open" if is_open else "closed")
        if row[8] in ("open", "closed"):  # enough segments: the margin's sign is the state
            assert (float(row[6]) > 0) == (row[8] == "closed")
        se = np.hypot(w.std(ddof=1) / np.sqrt(len(w)), student.std(ddof=1) / np.sqrt(len(student)))
        assert float(row[7]) == pytest.approx((student.mean() - w.mean()) / se, abs=0.006)
    assert {p.name: p.stat().st_mtime_ns for p in out.iterdir()} == before


def test_the_gate_check_script_ends_on_a_run_without_a_gate_with_one_line(tmp_path, capsys):
    pytest.importorskip("mujoco")
    out = tmp_path / "lea-v" / "seed0"
    trained_hopper_run(out, steps=200)
    script = experiment_script("gate_check")
    for folder, problem in [
        (out, "the run has no gate (advice.gate is not set)"),
        (tmp_path / "missing", "No such file or directory"),
    ]:
        with pytest.raises(SystemExit) as exit:
            script.main([str(folder)])
        assert exit.value.code == 2
        (line,) = capsys.readouterr().err.strip().splitlines()
        assert line.startswith("gate_check.py: error: ") and problem in line
