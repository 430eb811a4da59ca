"""Per-task losses for FCRNO2: berHu for depth (Laina et al.), and a choice for the sparse dirt mask."""

from __future__ import annotations

import functools

import torch
import torch.nn.functional as F


def berhu(pred: torch.Tensor, target: torch.Tensor, mask: torch.Tensor | None = None) -> torch.Tensor:
    """Reverse Huber: |x| if |x| <= c else (x^2 + c^2) / (2c), c = 0.2 max|x| over the batch's valid pixels."""
    err = (pred - target).abs()
    if mask is not None:
        err = err[mask]
    if err.numel() == 0:
        return pred.sum() * 0.0
    c = 0.2 * err.max().detach()
    if c <= 0:
        return err.mean()
    return torch.where(err <= c, err, (err**2 + c**2) / (2 * c)).mean()


def bce(logits: torch.Tensor, target: torch.Tensor) -> torch.Tensor:
    """Binary cross-entropy on logits."""
    return F.binary_cross_entropy_with_logits(logits, target)


def focal(logits: torch.Tensor, target: torch.Tensor, gamma: float = 2.0, alpha: float = 0.25) -> torch.Tensor:
    """Focal loss (Lin et al. 2017) on logits: down-weights the many easy background pixels."""
    ce = F.binary_cross_entropy_with_logits(logits, target, reduction="none")
    p = torch.sigmoid(logits)
    p_t = p * target + (1 - p) * (1 - target)
    a_t = alpha * target + (1 - alpha) * (1 - target)
    return (a_t * (1 - p_t) ** gamma * ce).mean()


def dice(logits: torch.Tensor, target: torch.Tensor, eps: float = 1.0) -> torch.Tensor:
    """Soft Dice loss on sigmoid probabilities, over the whole batch."""
    p = torch.sigmoid(logits)
    return 1 - (2 * (p * target).sum() + eps) / (p.sum() + target.sum() + eps)


def bce_dice(logits: torch.Tensor, target: torch.Tensor) -> torch.Tensor:
    """BCE plus Dice: per-pixel calibration and overlap together."""
    return bce(logits, target) + dice(logits, target)


DIRT_LOSSES = {
    "berhu": lambda pred, target: berhu(pred, target),
    "bce": bce,
    "focal": focal,
    "dice": dice,
    "bce_dice": bce_dice,
}
"""`berhu` is the paper's choice (the same loss as depth, on the raw output); the others take logits."""


def dirt_loss(name: str, **params: float):
    """The dirt loss function by its config name (`dirt_loss=focal`), with its parameters bound."""
    if name not in DIRT_LOSSES:
        raise ValueError(f"dirt_loss.name: unknown dirt loss {name!r} (known: {', '.join(DIRT_LOSSES)})")
    return functools.partial(DIRT_LOSSES[name], **params) if params else DIRT_LOSSES[name]
