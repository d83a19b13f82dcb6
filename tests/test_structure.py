"""The shape of the code: imports that run one way, a configuration that is data, method names
compared only in the method table, and the files a user expects at the root."""

from __future__ import annotations

import ast
import re
import subprocess
import sys
from pathlib import Path

import yaml

ROOT = Path(__file__).resolve().parents[1]
ALGORITHMS = ROOT / "advice_gym" / "algorithms"


def _module_name(path: Path) -> str:
    parts = path.relative_to(ROOT).with_suffix("").parts
    return ".".join(parts[:-1] if parts[-1] == "__init__" else parts)


def _runtime_imports(path: Path) -> set[str]:
    """Every module ``path`` imports when it runs, at module level or deferred inside a
    function; imports under ``if TYPE_CHECKING:`` are left out (they never run)."""
    tree = ast.parse(path.read_text())
    skipped: set[int] = set()
    for node in ast.walk(tree):
        if isinstance(node, ast.If) and "TYPE_CHECKING" in ast.unparse(node.test):
            skipped |= {id(child) for child in ast.walk(node)}
    found: set[str] = set()
    for node in ast.walk(tree):
        if id(node) in skipped:
            continue
        if isinstance(node, ast.Import):
            found |= {alias.name for alias in node.names}
        elif isinstance(node, ast.ImportFrom) and node.module and node.level == 0:
            found.add(node.module)
            found |= {f"{node.module}.{alias.name}" for alias in node.names}
    return found


def _graph(package: Path) -> dict[str, set[str]]:
    modules = {_module_name(p): p for p in package.rglob("*.py")}
    return {name: _runtime_imports(path) & set(modules) - {name} for name, path in modules.items()}


def _cycle(graph: dict[str, set[str]]) -> list[str] | None:
    state: dict[str, int] = {}  # 1: on the current path, 2: done
    path: list[str] = []

    def visit(node: str) -> list[str] | None:
        state[node] = 1
        path.append(node)
        for nxt in sorted(graph[node]):
            if state.get(nxt) == 1:
                return [*path[path.index(nxt) :], nxt]
            if nxt not in state and (found := visit(nxt)):
                return found
        state[node] = 2
        path.pop()
        return None

    for node in sorted(graph):
        if node not in state and (found := visit(node)):
            return found
    return None


def test_the_cycle_finder_finds_a_circle_and_accepts_a_chain():
    assert _cycle({"a": {"b"}, "b": {"c"}, "c": {"a"}}) == ["a", "b", "c", "a"]
    assert _cycle({"a": {"b"}, "b": {"c"}, "c": set()}) is None


def test_the_learners_import_no_circle_and_common_imports_nothing_above_it():
    graph = _graph(ALGORITHMS)
    assert "advice_gym.algorithms.methods" in graph["advice_gym.algorithms.trainer"]  # sane
    assert _cycle(graph) is None
    common = "advice_gym.algorithms.common"
    above = {
        f"{module} -> {target}"
        for module, targets in graph.items()
        if module.startswith(common)
        for target in targets
        if not target.startswith(common)
    }
    assert not above


def test_the_configuration_is_data_and_validating_one_imports_no_torch():
    config = ALGORITHMS / "common" / "config.py"
    assert not {m for m in _runtime_imports(config) if m.startswith("advice_gym")}
    code = (
        "import sys\n"
        "from advice_gym.algorithms import load_config\n"
        "load_config(overrides={'advice.method': 'lea-p', 'advice.options.beta_a': 3})\n"
        "from adapters.source_tasks import make_task\n"
        "make_task('advice_gym/HopperBigFoot-v0').close()\n"
        "import adapters.formats\n"
        "print('torch' in sys.modules)\n"
    )
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert out.stdout.strip() == "False"


def test_no_method_name_is_compared_outside_the_method_table():
    from advice_gym.algorithms import METHODS

    names = "|".join(re.escape(name) for name in METHODS)
    compared = re.compile(rf"""(==|!=)\s*["']({names})["']|["']({names})["']\s*(==|!=)""")
    table = {ALGORITHMS / "methods.py"}
    offenders = [
        f"{path.relative_to(ROOT)}:{number}: {line.strip()}"
        for folder in ("advice_gym", "adapters", "experiments", "benchmarks", "examples")
        for path in sorted((ROOT / folder).rglob("*.py"))
        if path not in table
        for number, line in enumerate(path.read_text().splitlines(), 1)
        if compared.search(line)
    ]
    assert not offenders


def test_the_license_citation_and_changelog_are_at_the_root():
    import advice_gym

    license_text = (ROOT / "LICENSE").read_text()
    assert license_text.startswith("MIT License")
    assert 'license = "MIT"' in (ROOT / "pyproject.toml").read_text()
    citation = yaml.safe_load((ROOT / "CITATION.cff").read_text())
    assert citation["cff-version"].startswith("1.2")
    assert citation["version"] == advice_gym.__version__
    assert citation["license"] == "MIT" and citation["authors"]
    titles = [reference["title"] for reference in citation["references"]]
    assert any("LEA" in title for title in titles)
    assert all(reference["authors"] for reference in citation["references"])
    changelog = (ROOT / "CHANGELOG.md").read_text()
    assert "## [Unreleased]" in changelog
    assert f"## [{advice_gym.__version__}]" in changelog


def test_a_method_with_options_of_its_own_is_one_module_and_one_entry(tmp_path):
    """Everything a new method with its own options needs, written here as its module would
    be: an options model, a learner, an acting rule and one entry. Its options are checked by
    the table and reach its learner; nothing else changes."""
    import numpy as np
    import pytest
    from conftest import pendulum_config
    from pydantic import BaseModel, ConfigDict, Field

    from advice_gym import CallableAdvisor
    from advice_gym.algorithms import METHODS, TD3, ConfigError, Method, Trainer, load_config
    from advice_gym.algorithms.methods import options_to_learner, register_method, resolve

    class ShareOptions(BaseModel):
        model_config = ConfigDict(extra="forbid", frozen=True)
        share: float = Field(0.5, ge=0.0, le=1.0)

    class Sharing(TD3):
        def __init__(self, *args, options: ShareOptions, **kwargs):  # type: ignore[no-untyped-def]
            super().__init__(*args, **kwargs)
            self.options = options

    def share_act(agent, obs, info, guided, rng, advice):  # type: ignore[no-untyped-def]
        if rng.random() < agent.options.share:
            guided.commit(0)
        return agent.act(obs, rng)

    register_method(
        Method(
            "share",
            "follow the first advisor a share of the steps (advice.options: share)",
            Sharing,
            act=share_act,
            uses_advisors=True,
            guided=True,
            random_advisor=False,
            min_advisors=1,
            options=ShareOptions,
            learner_options=options_to_learner,
        )
    )
    try:
        with pytest.raises(ConfigError, match=r"advice\.options\.share"):
            resolve(
                load_config(overrides={"advice.method": "share", "advice.options.share": 2}).advice
            )
        zero = CallableAdvisor(lambda obs: np.zeros((len(obs), 1)), name="zero")
        shares = {}
        for share in (0.0, 1.0):
            config = pendulum_config(
                tmp_path / str(share),
                "share",
                steps=300,
                **{
                    "eval_episodes": 1,
                    "advice.options.share": share,
                    "advice.commitment": 1,
                    "agent.hidden_sizes": [16],
                    "agent.warmup_steps": 100,
                },
            )
            trainer = Trainer(config, [zero])
            assert trainer.agent.options == ShareOptions(share=share)
            result = trainer.run()
            row = result.metrics_csv.read_text().splitlines()
            header, last = row[0].split(","), row[-1].split(",")
            shares[share] = float(last[header.index("acted_zero")])
        # share 1: the advisor acts at every step after the 100 random warm-up steps
        assert shares[0.0] == 0.0 and shares[1.0] == pytest.approx(200 / 300, abs=1e-3)
    finally:
        del METHODS["share"]
