"""What the built wheel holds: the two packages with all their data, and nothing else."""

from __future__ import annotations

import subprocess
import sys
import zipfile
from collections.abc import Iterator
from pathlib import Path

import pytest
from packaging.requirements import Requirement

import advice_gym

ROOT = Path(__file__).resolve().parents[1]
PACKAGES = ("advice_gym", "adapters")
DIST_INFO = f"advice_gym-{advice_gym.__version__}.dist-info"
BUILD = "import sys; from hatchling.build import build_wheel; print(build_wheel(sys.argv[1]))"


@pytest.fixture(scope="module")
def wheel(tmp_path_factory: pytest.TempPathFactory) -> Iterator[zipfile.ZipFile]:
    out = tmp_path_factory.mktemp("wheel")
    subprocess.run(
        [sys.executable, "-c", BUILD, str(out)], cwd=ROOT, check=True, capture_output=True
    )
    (path,) = out.glob("*.whl")
    with zipfile.ZipFile(path) as archive:
        assert archive.testzip() is None
        yield archive


def test_the_wheel_ships_every_file_of_both_packages(wheel: zipfile.ZipFile) -> None:
    on_disk = {
        path.relative_to(ROOT).as_posix()
        for name in PACKAGES
        for path in (ROOT / name).rglob("*")
        if path.is_file() and "__pycache__" not in path.parts
    }
    shipped = set(wheel.namelist())
    assert on_disk - shipped == set()
    # The data the code loads by package path, named so that a pattern change shows here.
    for data in (
        "advice_gym/py.typed",
        "adapters/py.typed",
        "advice_gym/zoo/manifest.json",
        "advice_gym/zoo/td3-HopperBigFoot.safetensors",
        "advice_gym/zoo/recipes/td3-HopperBigFoot.yaml",
    ):
        assert data in shipped


def test_the_wheel_holds_nothing_but_the_packages_and_their_metadata(
    wheel: zipfile.ZipFile,
) -> None:
    tops = {name.split("/", 1)[0] for name in wheel.namelist()}
    assert tops == {*PACKAGES, DIST_INFO}
    assert not [name for name in wheel.namelist() if "__pycache__" in name or name.endswith(".pyc")]


def test_the_wheel_declares_the_command_and_a_core_without_torch(wheel: zipfile.ZipFile) -> None:
    entry_points = wheel.read(f"{DIST_INFO}/entry_points.txt").decode()
    assert "advice-gym = adapters.cli:main" in entry_points
    metadata = wheel.read(f"{DIST_INFO}/METADATA").decode().splitlines()
    required = [
        Requirement(line.split(":", 1)[1]) for line in metadata if line.startswith("Requires-Dist:")
    ]
    assert sorted(r.name for r in required if r.marker is None) == [
        "gymnasium",
        "numpy",
        "pydantic",
        "pyyaml",
    ]
    torch = [r for r in required if r.name == "torch"]
    assert torch and all(r.marker is not None for r in torch)  # only in extras


def test_the_wheel_ships_the_license_and_declares_it(wheel: zipfile.ZipFile) -> None:
    shipped = [n for n in wheel.namelist() if n.startswith(DIST_INFO) and n.endswith("LICENSE")]
    assert shipped, wheel.namelist()
    assert wheel.read(shipped[0]) == (ROOT / "LICENSE").read_bytes()
    metadata = wheel.read(f"{DIST_INFO}/METADATA").decode().splitlines()
    assert "License-Expression: MIT" in metadata
    assert "License-File: LICENSE" in metadata
