"""Writing files safely: atomically, with the usual permissions, and caches in the user's folder."""

from __future__ import annotations

import contextlib
import os
import secrets
import sys
from collections.abc import Callable
from pathlib import Path
from typing import BinaryIO

__all__ = ["atomic_write", "user_cache_dir"]

CACHE_ENV = "ADVICE_GYM_CACHE"
"""Environment variable that overrides `user_cache_dir`."""


def atomic_write(path: str | Path, payload: bytes | Callable[[BinaryIO], object]) -> Path:
    """Write ``path`` atomically: a temporary file beside it, fsync, then a rename.

    A reader sees the old file or the new one, never a partial one, and a crash leaves the old
    file in place. The new file gets the mode a plain ``open()`` would give it (``0o666`` less
    the process's umask); the umask is neither read nor changed, so this is thread-safe.

    Args:
        path: the file to write; its folder is created if needed.
        payload: the bytes to write, or a function that writes into the open binary file
            (e.g. ``lambda f: torch.save(state, f)``).

    Returns:
        ``path`` as a `Path`.

    Examples:
        >>> import tempfile
        >>> target = Path(tempfile.mkdtemp()) / "out.bin"
        >>> atomic_write(target, b"abc").read_bytes()
        b'abc'
        >>> atomic_write(target, lambda f: f.write(b"xyz")).read_bytes()
        b'xyz'
    """
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    tmp = path.with_name(f".{path.name}.{secrets.token_hex(6)}.tmp")
    fd = os.open(tmp, os.O_WRONLY | os.O_CREAT | os.O_EXCL | getattr(os, "O_BINARY", 0), 0o666)
    try:
        with os.fdopen(fd, "wb") as handle:
            if isinstance(payload, (bytes, bytearray, memoryview)):
                handle.write(payload)
            else:
                payload(handle)
            handle.flush()
            os.fsync(handle.fileno())
        os.replace(tmp, path)
    except BaseException:
        with contextlib.suppress(FileNotFoundError):
            tmp.unlink()
        raise
    return path


def user_cache_dir(*parts: str) -> Path:
    """The per-user cache folder of advice-gym (created, private to the user), or a subfolder.

    ``$ADVICE_GYM_CACHE`` when set; otherwise the platform's user cache folder:
    ``$XDG_CACHE_HOME/advice-gym`` (default ``~/.cache/advice-gym``) on Linux,
    ``~/Library/Caches/advice-gym`` on macOS, ``%LOCALAPPDATA%\\advice-gym\\Cache`` on Windows.
    The folder name has a hyphen, so it can never be imported as a Python package.

    Examples:
        >>> import os, tempfile
        >>> os.environ["ADVICE_GYM_CACHE"] = tempfile.mkdtemp()
        >>> user_cache_dir("models").name
        'models'
        >>> del os.environ["ADVICE_GYM_CACHE"]
    """
    override = os.environ.get(CACHE_ENV)
    if override:
        root = Path(override).expanduser()
    elif sys.platform == "win32":
        base = os.environ.get("LOCALAPPDATA") or str(Path.home() / "AppData" / "Local")
        root = Path(base) / "advice-gym" / "Cache"
    elif sys.platform == "darwin":
        root = Path.home() / "Library" / "Caches" / "advice-gym"
    else:
        base = os.environ.get("XDG_CACHE_HOME") or str(Path.home() / ".cache")
        root = Path(base) / "advice-gym"
    root.mkdir(mode=0o700, parents=True, exist_ok=True)
    folder = root.joinpath(*parts)
    folder.mkdir(mode=0o700, parents=True, exist_ok=True)
    return folder
