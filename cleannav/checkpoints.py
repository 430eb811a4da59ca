"""Checkpoints: written atomically, read with `weights_only=True`, and checked before use."""

from __future__ import annotations

from pathlib import Path
from typing import Any

import torch

from cleannav.files import atomic_write


class CheckpointError(ValueError):
    """A checkpoint that cannot be used; the message names the file and the field."""


def save_checkpoint(path: str | Path, state: dict[str, Any]) -> Path:
    """Save `state` (tensors, numbers, strings, lists, dicts) atomically.

    torch.save writes through a Python file object, so a full disk surfaces as ENOSPC (named by
    `atomic_write`) instead of the C++ stream's bare "iostream error".
    """

    def write(tmp: Path) -> None:
        with open(tmp, "wb") as f:
            torch.save(state, f)

    return atomic_write(path, write)


def refuse_overwrite(path: str | Path, resume: bool) -> None:
    """A fresh run (resume=false) never overwrites an existing checkpoint."""
    if Path(path).exists() and not resume:
        raise FileExistsError(
            f"{path}: a checkpoint is already there; pass resume=true to continue it or choose another out"
        )


def load_checkpoint(path: str | Path, kind: str | tuple[str, ...], required: tuple[str, ...] = ()) -> dict[str, Any]:
    """Load a checkpoint of the given `kind` (or one of several) and check its required fields (dotted:
    ``config.model.views``)."""
    path = Path(path)
    kinds = (kind,) if isinstance(kind, str) else tuple(kind)
    if not path.is_file():
        raise CheckpointError(f"{path}: checkpoint not found")
    try:
        state = torch.load(path, map_location="cpu", weights_only=True)
    except Exception as err:
        raise CheckpointError(f"{path}: not a readable checkpoint (truncated or not a torch file): {err}") from err
    if not isinstance(state, dict) or state.get("kind") not in kinds:
        found = state.get("kind") if isinstance(state, dict) else type(state).__name__
        raise CheckpointError(f"{path}: kind is {found!r}, expected a {' or '.join(map(repr, kinds))} checkpoint")
    require(path, state, required)
    return state


def require(path: str | Path, state: dict[str, Any], required: tuple[str, ...]) -> None:
    """Check that a loaded checkpoint holds every dotted field in `required`."""
    for key in required:
        node = state
        for part in key.split("."):
            if not isinstance(node, dict) or part not in node:
                raise CheckpointError(
                    f"{path}: field {key!r} is missing (a {state.get('kind')!r} checkpoint of "
                    f"another version, or not written by CleanNav)"
                )
            node = node[part]


def _leaves(tree: Any, prefix: str = "") -> dict[str, Any]:
    if not isinstance(tree, dict) or not tree:
        return {prefix: tree}
    return {k: v for key, value in tree.items() for k, v in _leaves(value, f"{prefix}{key}.").items()}


def check_same_config(
    path: str | Path, saved: dict, current: dict, may_change: tuple[str, ...], added: dict[str, Any] | None = None
) -> None:
    """A resume goes on with the settings it was started with: any other difference names the field.

    `may_change` lists the dotted fields (or their parents) that a resume may set anew (a longer run,
    another logger, another device); `added` the fields newer than some checkpoints, each with the value
    those runs had (a checkpoint without the field resumes at that value).
    """
    saved_leaves, current_leaves = _leaves(saved), _leaves(current)
    for key, value in _leaves(added or {}).items():
        if not any(k.startswith(key) for k in saved_leaves):  # leaves are named with a trailing dot
            saved_leaves[key] = value
    for key in sorted(saved_leaves.keys() | current_leaves.keys()):
        name = key.rstrip(".")
        if any(name == field or name.startswith(field + ".") for field in may_change):
            continue
        before, now = saved_leaves.get(key, "<not set>"), current_leaves.get(key, "<not set>")
        if before != now:
            raise CheckpointError(
                f"{path}: config.{name} is {before!r} in the checkpoint but {now!r} now; a resume "
                f"keeps the run's settings (only {', '.join(may_change)} may change): drop the "
                f"override, or start a new run in another out"
            )
