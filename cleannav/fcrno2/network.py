"""A trained FCRNO2 on disk: its checkpoint kind, its config as plain data, and loading it by path
(used by perception, evaluation and training alike, so none of them imports a training loop)."""

from __future__ import annotations

import dataclasses
import functools
from pathlib import Path

import torch

from cleannav.checkpoints import CheckpointError, require
from cleannav.policy_format import POLICY_KIND, decode, read_policy_file
from modules.fcrn import FCRNO2, FCRNConfig

CHECKPOINT_KIND = "fcrno2"
PRECISIONS = ("auto", "fp32", "bf16")
"""FCRNO2's forward arithmetic: fp32, bf16 autocast (oneDNN's bf16 kernels on the CPU, AMX where present), or
auto: bf16 where the device runs it natively (`native_bf16`), else fp32; `bench/fcrn_speed.py` and
`bench/perception_speed.py` measure both."""


@functools.cache
def native_bf16(device_type: str) -> bool:
    """Whether the device runs bf16 in hardware: a CUDA GPU that supports it, or a CPU with AVX512-BF16 or AMX.
    Without them oneDNN emulates bf16, slower than fp32 (an AVX2-only EPYC: 5.5x slower at batch 8,
    `bench/fcrn_speed.py`); torch has no public query for these CPU features, hence `torch.cpu._is_*`."""
    if device_type == "cuda":
        return torch.cuda.is_available() and torch.cuda.is_bf16_supported()
    return device_type == "cpu" and (torch.cpu._is_avx512_bf16_supported() or torch.cpu._is_amx_tile_supported())


def resolve_precision(precision: str, device_type: str) -> str:
    """`auto` as this device resolves it (bf16 where native, else fp32); fp32 and bf16 as they are."""
    if precision not in PRECISIONS:
        raise ValueError(f"precision: expected one of {', '.join(PRECISIONS)}, got {precision!r}")
    return ("bf16" if native_bf16(device_type) else "fp32") if precision == "auto" else precision


def forward_at(model: FCRNO2, rgb: torch.Tensor, precision: str = "fp32") -> dict[str, torch.Tensor]:
    """FCRNO2's raw outputs as fp32, its forward run at `precision` (training, evaluation and perception alike)."""
    precision = resolve_precision(precision, rgb.device.type)
    with torch.autocast(rgb.device.type, dtype=torch.bfloat16, enabled=precision == "bf16"):
        return {key: value.float() for key, value in model(rgb).items()}


def load_fcrno2(path: str | Path, device: str | torch.device = "cpu") -> FCRNO2:
    """A trained FCRNO2, in eval mode, from its checkpoint or from a policy file (the FCRNO2 that robot
    perceives with, so a new robot can be trained on a shipped one's perception); its preset and L come from
    the file."""
    state = read_policy_file(path, (CHECKPOINT_KIND, POLICY_KIND))
    if state["kind"] == POLICY_KIND:
        return policy_fcrno2(path, state).to(device)
    require(path, state, ("model_config", "model"))
    return build_fcrno2(state["model_config"], state["model"], path).to(device).eval()


def policy_fcrno2(path: str | Path, state: dict) -> FCRNO2:
    """The FCRNO2 held in a loaded policy file's `fcrno2` field, in fp32."""
    held = state.get("fcrno2")
    if not isinstance(held, dict) or "model" not in held or "model_config" not in held:
        raise CheckpointError(
            f"{path}: field 'fcrno2' holds no FCRNO2 weights (a robot with "
            f"{state.get('config', {}).get('perception', {}).get('name')!r} perception)"
        )
    return build_fcrno2(held["model_config"], decode(held["model"], path, "fcrno2.model"), path, "fcrno2.")


def build_fcrno2(model_config: dict, weights: dict, path: str | Path, field: str = "") -> FCRNO2:
    """An FCRNO2 from a checkpoint's `model_config` and `model` fields (under `field` in the file `path`)."""
    try:
        config = dict(model_config)
        for key in ("input_size", "output_size", "tasks"):
            config[key] = tuple(config[key])
        model = FCRNO2(FCRNConfig(**config))
    except (TypeError, KeyError, ValueError) as err:
        raise CheckpointError(f"{path}: field '{field}model_config' is not a valid FCRNO2 config ({err})") from err
    try:
        model.load_state_dict(weights)
    except RuntimeError as err:
        raise CheckpointError(f"{path}: field '{field}model' does not fit its model_config ({err})") from err
    return model.eval()


def model_config_dict(model: FCRNO2) -> dict:
    """The model's config as plain data for a checkpoint."""
    return dataclasses.asdict(model.config)
