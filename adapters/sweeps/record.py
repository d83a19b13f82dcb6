"""A sweep folder belongs to one spec: what it records, and what a rerun may change.

The folder's ``spec.json`` is the spec that made its runs, and ``spec-history.jsonl`` lists
each spec the folder has run with: its canonical form's SHA-256, when, and how many runs it
added. A rerun may add seeds or conditions. It may not change a run that exists, drop a
condition that has runs, or change the pre-registration (`PREREGISTERED`: the score, the
threshold, the claims and the seeds a verdict needs). A spec that does is refused with the
keys that differ; it runs into a new ``--out``.
"""

from __future__ import annotations

import hashlib
import json
import time
from collections.abc import Sequence
from pathlib import Path
from typing import Any

from adapters.sweeps.spec import PREREGISTERED, Run, SweepSpec

__all__ = ["SweepFolderError", "check_folder", "record_spec", "spec_sha256"]

SPEC_FILE = "spec.json"
HISTORY_FILE = "spec-history.jsonl"


class SweepFolderError(ValueError):
    """A spec that would change the meaning of results already in its sweep folder."""


def canonical(spec: SweepSpec) -> dict[str, Any]:
    """The spec as plain JSON data: every key, defaults included."""
    return dict(spec.model_dump(mode="json"))


def spec_sha256(spec: SweepSpec) -> str:
    """The SHA-256 of the spec's canonical form (keys sorted, no whitespace).

    Examples:
        >>> spec = SweepSpec(name="demo", methods=("none",), seeds=(0,))
        >>> spec_sha256(spec) == spec_sha256(SweepSpec.model_validate(canonical(spec)))
        True
    """
    text = json.dumps(canonical(spec), sort_keys=True, separators=(",", ":"))
    return hashlib.sha256(text.encode()).hexdigest()


def recorded_spec(root: Path) -> SweepSpec | None:
    """The spec the folder's runs were made with, if it has one."""
    path = root / SPEC_FILE
    if not path.exists():
        return None
    return SweepSpec.model_validate(_respelled(json.loads(path.read_text())))


def _respelled(data: dict[str, Any]) -> dict[str, Any]:
    """A spec recorded before the method options moved into ``advice.options``: its flat
    ``advice.beta_a`` (and the like) in ``base`` and the variants, spelled as today."""
    from advice_gym.algorithms.methods import METHODS

    former = {k: v for method in METHODS.values() for k, v in method.former_keys.items()}

    def respell(overrides: dict[str, Any]) -> dict[str, Any]:
        out = {}
        for key, value in overrides.items():
            flat = key.removeprefix("advice.")
            moved = key.startswith("advice.") and flat in former
            out[f"advice.options.{former[flat]}" if moved else key] = value
        return out

    variants = data.get("variants") or {}
    return {
        **data,
        "base": respell(data.get("base") or {}),
        **({"variants": {k: respell(v) for k, v in variants.items()}} if variants else {}),
    }


def _difference(key: str, there: Any, now: Any) -> str:
    """One changed field of the pre-registration, in words; claims by their ids.

    >>> _difference("claims", [], [{"id": "M1"}, {"id": "M2"}])
    'claims: none there, M1, M2 now'
    >>> _difference("threshold", None, 300.0)
    'threshold: None there, 300.0 now'
    """
    if key != "claims":
        return f"{key}: {there!r} there, {now!r} now"
    ids_there, ids_now = ([str(c.get("id")) for c in cs or []] for cs in (there, now))
    if ids_there == ids_now:  # the same claims, some of them restated
        changed = sorted({a.get("id") for a, b in zip(there, now, strict=True) if a != b})
        return f"claims: {', '.join(map(str, changed))} changed"
    return f"claims: {', '.join(ids_there) or 'none'} there, {', '.join(ids_now) or 'none'} now"


def check_folder(spec: SweepSpec, root: Path, runs: Sequence[Run]) -> None:
    """Refuse ``spec`` when running it into ``root`` would change results already there.

    Args:
        spec: the spec about to run.
        root: its folder.
        runs: ``spec.runs(root)``.

    Raises:
        SweepFolderError: naming the first run whose configuration changed (and its keys),
            the changed pre-registration, or the dropped conditions that have runs.
    """
    from pydantic import ValidationError

    from advice_gym.algorithms import load_config
    from advice_gym.algorithms.methods import canonical_dump, read_config
    from advice_gym.algorithms.resume import config_differences

    old = recorded_spec(root)
    if old is not None:
        before, now = canonical(old), canonical(spec)
        changed = [k for k in ("name", *PREREGISTERED) if before.get(k) != now.get(k)]
        if changed:
            shown = "; ".join(_difference(k, before.get(k), now.get(k)) for k in changed)
            raise SweepFolderError(
                f"{root} holds the runs of another spec ({shown}): a changed name, score, "
                "threshold or claim is another experiment; give it a new --out"
            )
        kept = {r.id for r in runs}
        dropped = [r.id for r in old.runs(root) if r.id not in kept and r.folder.exists()]
        if dropped:
            raise SweepFolderError(
                f"{root}: this spec drops {len(dropped)} run(s) that exist there "
                f"({', '.join(dropped[:3])}{', ...' if len(dropped) > 3 else ''}); a spec may add "
                "seeds or conditions to its folder, not remove them: give it a new --out"
            )
    for run in runs:
        written = run.folder / "config.json"
        if not written.exists():
            continue
        config = load_config(overrides=run.config_overrides(spec.base))
        try:  # a key added since the run was made takes its default, as it had then
            made = read_config(json.loads(written.read_text()))
        except ValidationError:
            raise SweepFolderError(
                f"{written} holds a configuration this version cannot read: give the spec a "
                "new --out"
            ) from None
        keys = config_differences(canonical_dump(made), canonical_dump(config))
        keys = [k for k in keys if k != "threads"]
        if keys:
            raise SweepFolderError(
                f"{run.folder} was made with another configuration ({', '.join(keys)}): this "
                "spec would change a run that exists; give the changed spec a new --out"
            )


def record_spec(spec: SweepSpec, root: Path, added: int) -> None:
    """Write ``spec.json`` (when the spec is new to the folder) and its history line."""
    digest = spec_sha256(spec)
    old = recorded_spec(root)
    if old is not None and spec_sha256(old) == digest:
        return
    root.mkdir(parents=True, exist_ok=True)
    (root / SPEC_FILE).write_text(spec.model_dump_json(indent=2) + "\n")
    line = {"sha256": digest, "recorded": time.strftime("%Y-%m-%dT%H:%M:%S%z"), "runs_added": added}
    with (root / HISTORY_FILE).open("a") as handle:
        handle.write(json.dumps(line) + "\n")
