"""The schemas of `recipes/config/train_fcrno2.yaml` and `ablate_fcrno2.yaml`, and of their swappable
components, hydra config groups chosen by name: `fcrn` (the FCRNO2 preset: cpu, paper) and
`dirt_loss` (berhu, bce, focal, dice, bce_dice). Values are in the YAML files (`cleannav.configs`)."""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any, Optional

from omegaconf import MISSING

from cleannav.configs import COUNT, POSITIVE, RunConfig, one_of, ranged, register
from cleannav.fcrno2.losses import DIRT_LOSSES
from cleannav.fcrno2.network import PRECISIONS
from modules.fcrn import PRESETS, TASKS

SOURCE = "recipes/config/train_fcrno2.yaml (with its overrides)"
EVALUATE_SOURCE = "recipes/config/evaluate_fcrno2.yaml (with its overrides)"


@dataclass
class FCRNModelConfig:
    """`fcrn=cpu|paper`: the FCRNO2 preset (`modules.fcrn.PRESETS`), its L task blocks and its tasks."""

    preset: str = one_of(*PRESETS)
    L: int = ranged(0, integer=True)
    tasks: list[str] = one_of(*TASKS)
    input_size: Optional[list[int]] = MISSING
    """(H, W) the RGB is resized to; null keeps the preset's (128 x 160 cpu, 228 x 304 paper)."""


@dataclass
class DirtLossConfig:
    """`dirt_loss=berhu|bce|dice|bce_dice`: a dirt loss without parameters (`cleannav.fcrno2.losses`)."""

    name: str = one_of(*(n for n in DIRT_LOSSES if n != "focal"))


@dataclass
class FocalLossConfig:
    """`dirt_loss=focal`: Lin et al.'s focal loss, its focusing gamma and class weight alpha."""

    name: str = one_of("focal")
    gamma: float = ranged(0)
    alpha: float = ranged(0, 1)


@dataclass
class TaskLossConfig:
    depth_weight: float = ranged(0)
    dirt_weight: float = ranged(0)
    dirt_threshold: float = ranged(0, 1)


@dataclass
class FCRNOptimConfig:
    """Adam's rate, batch and epochs; `precision` bf16 runs the forward and losses in bf16 autocast (fp32
    weights and Adam), fp32 the exact arithmetic."""

    lr: float = ranged(**POSITIVE)
    batch_size: int = ranged(**COUNT)
    epochs: int = ranged(**COUNT)
    precision: str = one_of(*PRECISIONS)


@dataclass
class AugmentConfig:
    hflip: bool = MISSING


@dataclass
class TrainFCRNO2Config(RunConfig):
    """`recipes/config/train_fcrno2.yaml`."""

    data: str = MISSING
    fcrn: FCRNModelConfig = MISSING
    dirt_loss: Any = MISSING
    loss: TaskLossConfig = MISSING
    optim: FCRNOptimConfig = MISSING
    augment: AugmentConfig = MISSING
    time_limit_min: Optional[float] = ranged(0, open_low=True, optional=True)
    log_images: int = ranged(0, integer=True)
    data_in_ram: bool = MISSING


@dataclass
class AblateFCRNO2Config:
    """`recipes/config/ablate_fcrno2.yaml`: variants of train_fcrno2 by name, each its own overrides."""

    data: str = MISSING
    out: str = MISSING
    variants: dict[str, Any] = field(default_factory=dict)
    train: Any = MISSING


@dataclass
class EvaluateFCRNO2Config:
    """`recipes/config/evaluate_fcrno2.yaml`: a trained FCRNO2 (checkpoint or policy file) on splits of a dataset."""

    checkpoint: str = MISSING
    data: str = MISSING
    splits: list[str] = one_of("train", "val", "test")
    precision: str = one_of(*PRECISIONS)
    dirt_threshold: float = ranged(0, 1)
    out: Optional[str] = None


register(TrainFCRNO2Config, "train_fcrno2_schema")
register(EvaluateFCRNO2Config, "evaluate_fcrno2_schema")
register(AblateFCRNO2Config, "ablate_fcrno2_schema")
register(FCRNModelConfig, "fcrn_schema", "fcrn")
register(DirtLossConfig, "dirt_loss_schema", "dirt_loss")
register(FocalLossConfig, "focal_schema", "dirt_loss")
