"""A trained D3QNI2 on disk: its checkpoint kind and the config fields acting reads, so acting with a trained
robot never imports the training loop (`cleannav.d3qn.policy_file.load_robot` loads one)."""

from __future__ import annotations

CHECKPOINT_KIND = "d3qni2"
ACTING_FIELDS = ("perception.name", "image.width", "image.height", "reward.name", "model.views", "model.head", "seed")
"""The config fields `make_env` and `make_model` read to rebuild a trained robot for evaluation."""
