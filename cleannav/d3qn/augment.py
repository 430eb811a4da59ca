"""Left-right mirroring of sampled transitions. The base, its camera and the map view are symmetric about the
robot's heading, and neither the physics nor the reward (Eq. 5-10) tells left from right, so a transition seen in a
mirror is a transition of the mirrored room: its image views and map view flipped across their columns, its turns
swapped (LEFT with RIGHT, HALF_LEFT with HALF_RIGHT) in the action, the teacher's action and the `motion` view's
flags. A data augmentation in the spirit of DrQ (Kostrikov et al. 2020), which doubles the states a set of
teacher steps shows; written by hand because TorchRL's transforms flip images but not the actions with them."""

from __future__ import annotations

import torch
from tensordict import TensorDictBase

from cleannav.d3qn.replay import EXPERT_KEY
from envs.robot import FAST, HALF_LEFT, HALF_RIGHT, LEFT, RIGHT, SLOW, STRAIGHT
from modules.d3qn import VIEWS

MIRRORED = torch.tensor([FAST, SLOW, RIGHT, HALF_RIGHT, STRAIGHT, HALF_LEFT, LEFT])
"""Action i's mirror image (its own inverse): the speeds and straight ahead stay, the turns swap sides."""
FLIPPED = tuple(view.key for name, view in VIEWS.items() if view.net != "flat")
"""The views that are pictures, their last dim the image's columns from left to right."""
PERMUTED = (VIEWS["motion"].key,)
"""The views whose last dim holds one flag an action."""


def _mirror_actions(action: torch.Tensor) -> torch.Tensor:
    """Indices (B,) or one-hot rows (B, 7), mirrored."""
    index = MIRRORED.to(action.device)
    return index[action.long()].to(action.dtype) if action.ndim == 1 else action[..., index]


def mirror(sample: TensorDictBase, mask: torch.Tensor) -> TensorDictBase:
    """`sample` (B,) with the transitions where `mask` (B,) is set mirrored (a new tensordict; `sample` is left as
    it is): every view now and next, `action` and `expert_action`."""
    out = sample.clone(False)
    for key in out.keys(include_nested=True, leaves_only=True):
        name = key if isinstance(key, str) else key[-1]
        value = out.get(key)
        if name in FLIPPED:
            mirrored = value.flip(-1)
        elif name in PERMUTED:
            mirrored = value[..., MIRRORED.to(value.device)]
        elif name in ("action", EXPERT_KEY):
            mirrored = _mirror_actions(value)
        else:
            continue
        where = mask.reshape(-1, *(1,) * (value.ndim - 1)).to(value.device)
        out.set(key, torch.where(where, mirrored, value))
    return out


def mirror_half(sample: TensorDictBase, generator: torch.Generator | None = None) -> TensorDictBase:
    """`sample` with each transition mirrored with probability 1/2."""
    return mirror(sample, torch.rand(sample.shape[0], generator=generator) < 0.5)
