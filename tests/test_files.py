"""Atomic writes with the usual permissions, and caches in the user's folder only."""

from __future__ import annotations

import os
import stat
import subprocess
import sys
import tempfile
import threading
from pathlib import Path

import pytest

from advice_gym.files import atomic_write, user_cache_dir


def test_atomic_write_gives_the_usual_mode_and_leaves_the_umask_alone(tmp_path):
    old = os.umask(0o027)
    try:
        path = atomic_write(tmp_path / "a.bin", b"x")
        assert stat.S_IMODE(path.stat().st_mode) == 0o640
        assert os.umask(0o027) == 0o027  # unchanged by the write
    finally:
        os.umask(old)
    assert [p.name for p in tmp_path.iterdir()] == ["a.bin"]  # no temporary file left


def test_atomic_writes_from_threads_never_leave_a_partial_file(tmp_path):
    target = tmp_path / "shared.bin"
    payloads = [bytes([i]) * 100_000 for i in range(8)]
    threads = [threading.Thread(target=atomic_write, args=(target, p)) for p in payloads]
    for thread in threads:
        thread.start()
    for thread in threads:
        thread.join()
    assert target.read_bytes() in payloads


def test_a_failed_write_keeps_the_old_file(tmp_path):
    target = atomic_write(tmp_path / "keep.bin", b"old")

    def explode(handle):
        handle.write(b"partial")
        raise RuntimeError("disk full")

    with pytest.raises(RuntimeError):
        atomic_write(target, explode)
    assert target.read_bytes() == b"old" and len(list(tmp_path.iterdir())) == 1


def test_the_cache_is_per_user_and_cannot_be_imported(monkeypatch, tmp_path):
    monkeypatch.delenv("ADVICE_GYM_CACHE", raising=False)
    monkeypatch.setenv("XDG_CACHE_HOME", str(tmp_path / "xdg"))
    folder = user_cache_dir("models")
    assert folder == tmp_path / "xdg" / "advice-gym" / "models"
    assert stat.S_IMODE((tmp_path / "xdg" / "advice-gym").stat().st_mode) == 0o700
    assert not (tmp_path / "xdg" / "advice-gym").name.isidentifier()
    monkeypatch.setenv("ADVICE_GYM_CACHE", str(tmp_path / "mine"))
    assert user_cache_dir() == tmp_path / "mine"


def test_edited_models_stay_out_of_the_temp_dir_and_are_checked_before_reuse(monkeypatch, tmp_path):
    from adapters.source_tasks.mujoco_edits import scaled_model_xml

    temp = tmp_path / "tmp"
    temp.mkdir()
    monkeypatch.setattr(tempfile, "tempdir", str(temp))
    monkeypatch.setenv("ADVICE_GYM_CACHE", str(tmp_path / "cache"))
    path = scaled_model_xml("Hopper", {"foot": 1.25})
    assert Path(path).parent == tmp_path / "cache" / "models"
    assert list(temp.iterdir()) == []
    good = path.read_text()
    path.write_text("<mujoco/>")  # a damaged or tampered cache entry
    assert scaled_model_xml("Hopper", {"foot": 1.25}).read_text() == good


def test_python_started_from_the_temp_dir_still_imports_advice_gym(tmp_path):
    """The old cache folder ``$TMPDIR/advice_gym`` shadowed the package for such processes."""
    env = {**os.environ, "TMPDIR": str(tmp_path), "ADVICE_GYM_CACHE": ""}
    env["XDG_CACHE_HOME"] = str(tmp_path / "xdg")
    script = (
        "import adapters.source_tasks, gymnasium as gym; "
        "gym.make('advice_gym/HopperBigFoot-v0').reset(seed=0)"
    )
    subprocess.run([sys.executable, "-c", script], check=True, env=env, cwd=tmp_path)
    assert not (tmp_path / "advice_gym").exists()
    check = "from advice_gym import GuidedEnv; print(GuidedEnv.__name__)"
    out = subprocess.run(
        [sys.executable, "-c", check], capture_output=True, text=True, env=env, cwd=tmp_path
    )
    assert out.stdout.strip() == "GuidedEnv", out.stderr
