"""What a policy file is, for every loader that reads one (FCRNO2 perception and D3QNI2 acting): its kind, its
format version, and the weight encodings.

Weights are stored in one of `ENCODINGS`, each turned back into fp32 on loading: fp32; fp16; compact (fp16, but
the dueling head's value stream as int8 with one fp32 scale per output row: Q = V + A - mean(A), so V adds the
same number to every action's Q and the greedy action, argmax A, is the fp16 file's, up to fp32 rounding of the
sum); or int8 (every large linear layer as int8, the rest fp16). The int8 rows are written here because
TorchRL and torch.ao's quantized modules do not load through `torch.load(weights_only=True)`.
"""

from __future__ import annotations

from pathlib import Path

import torch

from cleannav.checkpoints import CheckpointError, load_checkpoint

POLICY_KIND = "cleannav_policy"
FORMAT_VERSION = 1
ENCODINGS = ("fp32", "fp16", "compact", "int8")
INT8_MIN_ELEMENTS = 1 << 20
"""2-D weights of at least this many elements (D3QNI2's 8,320 x 512 dueling layers) go to int8: with `int8` all of
them, with `compact` the value stream's (its state-dict name holds `VALUE_STREAM`)."""
VALUE_STREAM = ".head.value."


def encode(weights: dict[str, torch.Tensor], encoding: str) -> dict:
    """A state dict in `encoding` (see the module docstring)."""
    if encoding not in ENCODINGS:
        raise ValueError(f"weights: expected one of {', '.join(ENCODINGS)}, got {encoding!r}")
    out: dict = {}
    for name, tensor in weights.items():
        if not tensor.is_floating_point() or encoding == "fp32":
            out[name] = tensor.clone()
        elif (
            tensor.ndim == 2
            and tensor.numel() >= INT8_MIN_ELEMENTS
            and (encoding == "int8" or (encoding == "compact" and VALUE_STREAM in name))
        ):
            scale = tensor.abs().amax(dim=1).clamp_min(1e-12) / 127.0
            out[name] = {"int8": (tensor / scale[:, None]).round().clamp(-127, 127).to(torch.int8), "scale": scale}
        else:
            out[name] = tensor.to(torch.float16)
    return out


def decode(weights: dict, path: str | Path = "<policy file>", field: str = "actor") -> dict[str, torch.Tensor]:
    """An encoded state dict back in fp32; a field of the wrong type or shape, or a weight that is not finite, raises
    `CheckpointError` naming the file `path` and the field (`actor.<name>`)."""
    if not isinstance(weights, dict):
        raise CheckpointError(f"{path}: field '{field}' is a {type(weights).__name__}, not a state dict")
    out = {}
    for name, value in weights.items():
        key = f"{field}.{name}"
        if isinstance(value, dict):
            value = _int8_rows(value, path, key)
        if not isinstance(value, torch.Tensor):
            raise CheckpointError(f"{path}: field '{key}' is a {type(value).__name__}, not a tensor")
        if value.is_floating_point() and not bool(torch.isfinite(value).all()):
            raise CheckpointError(f"{path}: field '{key}' holds NaN or infinite weights")
        out[name] = value.float() if value.is_floating_point() else value
    return out


def _int8_rows(value: dict, path: str | Path, key: str) -> torch.Tensor:
    """An int8 weight with its per-row scale back in fp32 (errors name the field)."""
    rows, scale = value.get("int8"), value.get("scale")
    for part, tensor in (("int8", rows), ("scale", scale)):
        if not isinstance(tensor, torch.Tensor):
            raise CheckpointError(f"{path}: field '{key}.{part}' is missing or not a tensor")
    if rows.ndim != 2 or scale.shape != (rows.shape[0],):
        raise CheckpointError(
            f"{path}: field '{key}.scale' has shape {tuple(scale.shape)}; its int8 rows {tuple(rows.shape)} need "
            f"one scale each, ({rows.shape[0]},)"
        )
    return rows.float() * scale.float()[:, None]


def read_policy_file(path: str | Path, kinds: tuple[str, ...]) -> dict:
    """A policy file or checkpoint read once: its kind one of `kinds`, and a policy file's format version and weight
    encoding checked once; each part then decodes its own section (errors name the file and the field)."""
    state = load_checkpoint(path, kinds)
    if state["kind"] == POLICY_KIND:
        check_format(path, state)
    return state


def check_format(path: str | Path, state: dict) -> None:
    """A loaded policy file's format version and weight encoding (errors name the file and the field)."""
    if state.get("format_version") != FORMAT_VERSION:
        raise CheckpointError(
            f"{path}: field 'format_version' is {state.get('format_version')!r}; this CleanNav "
            f"reads format {FORMAT_VERSION} (export the run again with recipes/export.py)"
        )
    if state.get("encoding") not in ENCODINGS:
        raise CheckpointError(f"{path}: field 'encoding' is {state.get('encoding')!r}, expected one of {ENCODINGS}")
