"""The bundled examples run and report what they claim."""

from __future__ import annotations

import sys
from pathlib import Path

EXAMPLES = Path(__file__).resolve().parents[1] / "examples"
sys.path.insert(0, str(EXAMPLES))

import bandit_over_advisors  # noqa: E402


def test_bandit_example_counts_every_step_and_uses_commitment():
    result = bandit_over_advisors.run(episodes=3, seed=0, commitment=5)
    counts = result["counts"]
    assert set(counts) == {"stand", "lean-forward", "push-off", "random", "agent"}
    assert len(result["returns"]) == 3
    advisor_steps = sum(v for k, v in counts.items() if k != "agent")
    assert advisor_steps > 0 and counts["agent"] > 0


def test_main_job_summary_reads_the_runs(tmp_path):
    import csv

    import lea_vs_ddpg

    folders = {}
    for label, returns, advised in (
        ("LEA-V", [200, 1100, 1500], 0.4),
        ("DDPG", [100, 300, 900], 0),
    ):
        folder = tmp_path / label
        folder.mkdir()
        with (folder / "metrics.csv").open("w", newline="") as handle:
            columns = ["step", "eval_return", "steps_per_s", "acted_a", "acted_student"]
            writer = csv.DictWriter(handle, fieldnames=columns)
            writer.writeheader()
            for i, value in enumerate(returns):
                writer.writerow(
                    {
                        "step": 1000 * (i + 1),
                        "eval_return": value,
                        "steps_per_s": 80,
                        "acted_a": advised,
                        "acted_student": 1 - advised,
                    }
                )
        folders[label] = [folder]
    rows = lea_vs_ddpg.summarise(folders, threshold=1000)
    assert rows[0]["final return"] == "1500" and rows[0]["steps to 1000"] == "2000"
    assert rows[1]["steps to 1000"] == "not reached" and rows[0]["advisors acted"] == "40.0%"
    assert lea_vs_ddpg.markdown(rows).startswith("| method | seeds |")


def test_main_job_runs_end_to_end(tmp_path, monkeypatch, capsys):
    """A few hundred steps of the main job (all warm-up): runs, curves, summary."""
    import lea_vs_ddpg

    out = tmp_path / "main"
    monkeypatch.setattr(sys, "argv", ["lea_vs_ddpg.py", "--steps", "200", "--out", str(out)])
    lea_vs_ddpg.main()
    printed = capsys.readouterr().out
    assert "| LEA-V | 1 |" in printed and "| DDPG | 1 |" in printed
    assert (out / "curves.png").read_bytes()[:4] == b"\x89PNG"
    assert (out / "lea-v" / "seed0" / "metrics.csv").exists()
    assert (
        "Command: `python examples/lea_vs_ddpg.py --steps 200" in (out / "summary.md").read_text()
    )


def test_the_single_file_ddpg_follows_advice_in_a_short_run():
    import ddpg_guided_single_file as example

    args = example.parse_args(
        ["--total-steps", "600", "--learning-starts", "200", "--batch-size", "32"]
    )
    counts = example.train(args)
    assert sum(counts.values()) == 600
    advised = sum(v for k, v in counts.items() if k != "agent")
    assert 0 < advised < 400  # consulted at 20% of the 400 learning steps, C = 5 each
    assert set(counts) == {
        "td3-HopperBigFoot",
        "td3-HopperGravityThreeQuarters",
        "td3-HopperSmallThigh",
        "random",
        "agent",
    }
