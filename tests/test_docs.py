"""Every fenced ``python`` block of the README and the documentation runs.

Each page is one program: its blocks run in order in one namespace, in a fresh folder (a
block that writes files writes them there). A block that is not meant to run uses another
fence (``text``, ``bash``, ``yaml``).
"""

from __future__ import annotations

import re
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parent.parent
PAGES = [ROOT / "README.md", *sorted((ROOT / "docs").rglob("*.md"))]
FENCE = re.compile(r"^```python\n(.*?)^```$", re.S | re.M)


def python_blocks(page: Path) -> list[tuple[int, str]]:
    """``(first line, code)`` of each fenced python block of ``page``."""
    text = page.read_text()
    return [(text[: m.start()].count("\n") + 2, m.group(1)) for m in FENCE.finditer(text)]


def test_the_blocks_are_found():
    blocks = python_blocks(ROOT / "docs" / "index.md")
    assert blocks and all(code.strip() for _, code in blocks)


@pytest.fixture
def registries():
    """Pages may register methods or formats (as the docs show); each page starts afresh."""
    from adapters.formats import FORMATS
    from advice_gym.algorithms.methods import METHODS

    saved = [(registry, dict(registry)) for registry in (METHODS, FORMATS)]
    yield
    for registry, entries in saved:
        registry.clear()
        registry.update(entries)


# torch.onnx.export(dynamo=False), as the advisors page uses it, is deprecated since torch 2.9
@pytest.mark.filterwarnings("ignore:You are using the legacy TorchScript:DeprecationWarning")
@pytest.mark.filterwarnings("ignore:The feature will be removed:DeprecationWarning")
@pytest.mark.parametrize(
    "page",
    [p for p in PAGES if python_blocks(p)],
    ids=lambda p: str(p.relative_to(ROOT)),
)
def test_every_python_block_of_the_page_runs(page, tmp_path, monkeypatch, registries):
    monkeypatch.chdir(tmp_path)
    namespace: dict[str, object] = {"__name__": "__docs__"}
    for line, code in python_blocks(page):
        where = f"{page.relative_to(ROOT)}:{line}"
        exec(compile(code, where, "exec"), namespace)


SCRIPTS = sorted(
    path
    for folder in ("experiments", "benchmarks", "examples")
    for path in (ROOT / folder).glob("*.py")
    if ">>>" in path.read_text()
)


@pytest.mark.parametrize("script", SCRIPTS, ids=lambda p: f"{p.parent.name}/{p.name}")
def test_the_doctests_of_the_scripts_beside_the_package_pass(script):
    """pytest's ``--doctest-modules`` collects the packages; these scripts are loaded here."""
    import doctest

    from conftest import script_module

    result = doctest.testmod(script_module(script), optionflags=doctest.ELLIPSIS)
    assert result.attempted > 0 and result.failed == 0, result
