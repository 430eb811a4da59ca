"""A trained D3QNI2 on disk: its checkpoint kind and what evaluation needs to rebuild it, so acting
with a trained robot never imports the training loop."""

from __future__ import annotations

from pathlib import Path

from cleannav.checkpoints import load_checkpoint

CHECKPOINT_KIND = "d3qni2"
ACTING_FIELDS = ("perception.name", "image.width", "image.height", "reward.name", "model.views", "model.head",
                 "seed")
"""The config fields `make_env` and `make_model` read to rebuild a trained robot for evaluation."""


def load_acting_state(path: str | Path) -> dict:
    """A D3QNI2 checkpoint with what acting needs (the actor's weights and the config that built it)."""
    return load_checkpoint(path, CHECKPOINT_KIND, ("actor", *(f"config.{key}" for key in ACTING_FIELDS)))
