"""The command line's ``--advisor PATH[:FORMAT][,KEY=VALUE...]``, read into an advisor spec."""

from __future__ import annotations

from typing import Any

from adapters.formats import FORMATS, AdvisorSpecError

__all__ = ["parse_advisor_argument"]


def parse_advisor_argument(text: str) -> dict[str, Any]:
    """Parse the command line's ``--advisor PATH[:FORMAT][,KEY=VALUE...]`` into a spec.

    A format that takes no file is given alone (``random``, ``random,name=noise``). Values are
    read as YAML scalars (``true``, ``1.5``, ``[-1, 1]``).

    Examples:
        >>> parse_advisor_argument("policy.onnx:onnx,squashed=true,name=cheetah")
        {'path': 'policy.onnx', 'format': 'onnx', 'name': 'cheetah', 'options': {'squashed': True}}
        >>> parse_advisor_argument("random")
        {'path': None, 'format': 'random', 'name': None, 'options': {}}
    """
    import yaml

    head, *pairs = text.split(",")
    options: dict[str, Any] = {}
    name = None
    for pair in pairs:
        key, sep, value = pair.partition("=")
        if not sep or not key.strip():
            raise AdvisorSpecError(
                f"--advisor {text!r}: expected KEY=VALUE after the comma, got {pair!r}"
            )
        parsed = yaml.safe_load(value) if value.strip() else None
        if key.strip() == "name":
            name = str(value.strip())
        else:
            options[key.strip()] = parsed
    if head in FORMATS and not FORMATS[head].needs_path:
        return {"path": None, "format": head, "name": name, "options": options}
    path, sep, fmt = head.rpartition(":")
    if not sep or fmt not in FORMATS:
        if sep and fmt and "/" not in fmt and "\\" not in fmt:
            raise AdvisorSpecError(
                f"--advisor {text!r}: unknown format {fmt!r} (known: {', '.join(sorted(FORMATS))})"
            )
        path, fmt = head, "native"
    if not path:
        raise AdvisorSpecError(f"--advisor {text!r}: no file given")
    return {"path": path, "format": fmt, "name": name, "options": options}
