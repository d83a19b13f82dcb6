"""The results page and the README quote their reports: no interval in their prose drifts from
the data it cites."""

from __future__ import annotations

import re
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
PAGE = ROOT / "docs" / "results.md"
NUMBER = r"-?\d[\d,]*(?:\.\d+)?"
INTERVAL = re.compile(rf"({NUMBER}) \[({NUMBER}), ({NUMBER})\]")
"""A quoted estimate with its interval: ``288 [255, 343]``."""
CITED = re.compile(r"(?:\(|\")(?:docs/)?(results/[\w./-]+?\.md)")


def sections(text: str) -> list[tuple[str, str]]:
    """``(heading, body)`` for each ``##``/``###`` section of a markdown page."""
    parts = re.split(r"^(#{2,3} .*)$", text, flags=re.MULTILINE)
    return [(parts[i].strip(), parts[i + 1]) for i in range(1, len(parts) - 1, 2)]


def prose(body: str) -> str:
    """The section without its tables, code blocks and included snippets."""
    kept, fenced = [], False
    for line in body.splitlines():
        if line.startswith("```"):
            fenced = not fenced
            continue
        if not fenced and not line.lstrip().startswith("|") and "--8<--" not in line:
            kept.append(line)
    return " ".join(kept)


def _value(text: str) -> float:
    return float(text.replace(",", ""))


def _decimals(text: str) -> int:
    return len(text.split(".")[1]) if "." in text else 0


def quoted_in(triple: tuple[str, str, str], sources: list[str]) -> bool:
    """Whether some interval of the sources rounds to the quoted one at its precision."""
    for source in sources:
        for found in INTERVAL.findall(source):
            if all(
                round(_value(f), _decimals(q)) == _value(q)
                or abs(_value(f) - _value(q)) <= 0.5 * 10 ** -_decimals(q) + 1e-9
                for q, f in zip(triple, found, strict=True)
            ):
                return True
    return False


CHECKED = [
    (f"{page.name}: {heading}", body)
    for page in (PAGE, ROOT / "README.md")  # the README opens with the same answer
    for heading, body in sections(page.read_text())
    if CITED.search(body) and INTERVAL.search(prose(body))
]


def test_the_page_has_sections_that_quote_their_reports():
    headings = [heading for heading, _ in CHECKED]
    assert any("Fig. 5" in h for h in headings) and any("Fig. 6" in h for h in headings)
    assert any(h.startswith("README.md: ## Does advice pay?") for h in headings)


@pytest.mark.parametrize(("heading", "body"), CHECKED, ids=[h for h, _ in CHECKED])
def test_every_interval_in_the_prose_is_in_a_report_the_section_cites(heading, body):
    cited = sorted(set(CITED.findall(body)))
    sources = [(ROOT / "docs" / path).read_text() for path in cited]
    missing = [
        " ".join((t[0], f"[{t[1]},", f"{t[2]}]"))
        for t in INTERVAL.findall(prose(body))
        if not quoted_in(t, sources)
    ]
    assert not missing, f"{heading}: not in {cited}: {missing}"


def test_a_drifted_number_is_caught():
    report = "| lea-v | weak | 3 | 287.6 ± 39.4 | 287.6 [254.7, 343.1] |"
    assert quoted_in(("288", "255", "343"), [report])
    assert not quoted_in(("288", "255", "345"), [report])
    assert not quoted_in(("109", "67", "183"), [report])
