"""Import heavy optional libraries with a message naming the extra that provides them."""

from __future__ import annotations

import importlib
from types import ModuleType


def require(module: str, extra: str, purpose: str) -> ModuleType:
    """Import ``module`` or raise an ``ImportError`` that says which extra to install.

    Args:
        module: the module to import, e.g. ``"onnxruntime"``.
        extra: the advice-gym extra that installs it, e.g. ``"onnx"``.
        purpose: what needs it, for the message.
    """
    try:
        return importlib.import_module(module)
    except ImportError as exc:
        raise ImportError(
            f"{purpose} needs the '{module}' package, which is not installed: "
            f"pip install 'advice-gym[{extra}]'"
        ) from exc
