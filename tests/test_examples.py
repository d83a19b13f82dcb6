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
