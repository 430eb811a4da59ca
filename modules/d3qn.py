"""D3QNI2: one CNN per view ("one view, one net", Section III-E), fused into a dueling head (Eq. 3).

Each view's CNN has Xie et al.'s layers: 32@10x14/8, 64@4x4/2, 64@3x3/1, TF-style SAME padding and
ReLU. At the paper's 160 x 128 perception output, the depth view (4 x 128 x 160) gives 16x20x32 after
the first conv and the cropped dirt view (4 x 77 x 160) 10x20x32; any other image size gives its own
(`view_shape`). Views arrive as uint8 stacks; each CNN first divides by its view's scale (`scales`: the bytes per
unit that perception encoded it with). Beside the
paper's two camera views, two of the robot's own sensors (not the paper's) are fed to the head as they are
(no CNN): `bumper`, the last 4 steps' contact flags, the bumper every cleaning robot has; and `motion`, the
last 4 steps' wheel command (v, w) as 7 flags, one per action, set where the value that action sets is in
force (2 actions set v and 5 set w, each keeping the other, as Xie et al.'s: the command persists, so a
camera-only network cannot tell whether it is turning). `map` (not the paper's) is the robot's memory: a
heading-up crop of its own floor map around it, one channel per layer (`cleannav.navigation.map_view`), read by a
small CNN of its own (`MAP_CONVS`). A new view is one entry in `VIEWS`; a new head is one class in `HEADS`, naming the
layers that read the features (`reads`).
"""

from __future__ import annotations

import dataclasses
import functools
import itertools
import math

import torch
import torch.nn.functional as F
from torch import nn

from envs.cleaning_env import DIRT_CROP_TOP
from envs.robot import N_ACTIONS

FRAMES = 4
IMAGE_SIZE = (128, 160)
"""(H, W) of the perception output the paper feeds D3QNI2: FCRNO2's 160 x 128 depth and dirt."""


def dirt_rows(height: int) -> int:
    """Rows the dirt view keeps: the bottom 60 % of the image, the top 40 % being walls (Section III-F);
    77 of 128 (rows 51..127)."""
    return height - int(round(DIRT_CROP_TOP * height))


MAP_CELLS = 64
"""The map view's side in cells: 64 x 0.2 m, 12.8 m around the robot, room to room in a home."""
MAP_LAYERS = 5
"""The map view's channels: obstacles, seen floor, remembered dirt, the robot's trail, frontiers."""


@dataclasses.dataclass(frozen=True)
class View:
    """A stacked input: its tensordict key and its rows out of a perception image's height (`cropped`), or a fixed
    (H, W) `size` of its own; `net`, what reads it: `xie` (Xie et al.'s CNN), `flat` (a sensor's flags, no CNN) or
    `map` (`MAP_CONVS`); `channels`, its channels; `stacked`, whether they are the last `FRAMES` frames of one
    picture (CatFrames' stack) or one picture a step."""

    key: str
    cropped: bool = False
    size: tuple[int, int] | None = None
    net: str = "xie"
    channels: int = FRAMES
    stacked: bool = True

    def shape(self, image_size: tuple[int, int] = IMAGE_SIZE) -> tuple[int, int, int]:
        """(channels, H, W) of the stack for perception images of (H, W) `image_size`."""
        if self.size is not None:
            return self.channels, *self.size
        h, w = image_size
        return self.channels, dirt_rows(h) if self.cropped else h, w


VIEWS = {
    "depth": View("depth_stack"),
    "dirt": View("dirt_stack", cropped=True),
    "bumper": View("bumper_stack", size=(1, 1), net="flat"),  # 0 or 1: the step's motion touched an obstacle
    "motion": View("motion_stack", size=(1, N_ACTIONS), net="flat"),  # 0 or 1: action i's v or w is in force
    "map": View("map_stack", size=(MAP_CELLS, MAP_CELLS), net="map", channels=MAP_LAYERS, stacked=False),  # 0 or 255
}
IMAGE_VIEWS = tuple(name for name, view in VIEWS.items() if view.size is None)
"""The views perception draws (depth, dirt); the rest come from the robot's own sensors and its own map."""


def _truncated_normal_(module: nn.Module) -> None:
    """Xie's initialisation: weights truncated normal with std 0.01, biases 0."""
    if isinstance(module, (nn.Conv2d, nn.Linear)):
        nn.init.trunc_normal_(module.weight, std=0.01, a=-0.02, b=0.02)
        nn.init.zeros_(module.bias)


class SameConv(nn.Conv2d):
    """A conv with TensorFlow's SAME padding for any stride: output = ceil(input / stride).

    The even part of the padding is the conv's own (no padded copy of the input); only an odd total pads
    one more row or column at the bottom or right, where TensorFlow puts it.
    """

    def forward(self, x: torch.Tensor) -> torch.Tensor:
        pads = [
            max((math.ceil(size / s) - 1) * s + k - size, 0)
            for size, k, s in zip(x.shape[-2:], self.kernel_size, self.stride)
        ]
        if any(total % 2 for total in pads):
            x = F.pad(x, [0, pads[1] % 2, 0, pads[0] % 2])
        return F.conv2d(x, self.weight, self.bias, self.stride, [total // 2 for total in pads])


XIE_CONVS = ((32, (10, 14), (8, 8)), (64, (4, 4), (2, 2)), (64, (3, 3), (1, 1)))
"""Xie et al.'s conv layers for a camera view: (out channels, kernel, stride) each."""
MAP_CONVS = ((32, (4, 4), (2, 2)), (64, (4, 4), (2, 2)), (64, (3, 3), (2, 2)), (64, (3, 3), (2, 2)))
"""The map view's: Xie's are shaped for a 160 x 128 camera frame; a 64 x 64 top-down grid halves four times to
4 x 4, 1,024 features (a quarter of what 8 x 8 would feed each dueling layer, which keeps a navigator's policy file
under 20 MB)."""


class ViewCNN(nn.Module):
    """A view's conv layers (`convs`: (out channels, kernel, stride) each, SAME padding, ReLU after each), flattened:
    Xie et al.'s three by default."""

    def __init__(
        self,
        view: View,
        image_size: tuple[int, int] = IMAGE_SIZE,
        scale: float = 1.0,
        convs: tuple[tuple[int, tuple[int, int], tuple[int, int]], ...] = XIE_CONVS,
    ) -> None:
        super().__init__()
        self.scale = scale
        channels, h, w = view.shape(image_size)
        layers = []
        for out, kernel, stride in convs:
            layers += [SameConv(channels, out, kernel, stride), nn.ReLU()]
            channels, h, w = out, math.ceil(h / stride[0]), math.ceil(w / stride[1])
        self.net = nn.Sequential(*layers, nn.Flatten())
        self.features = channels * h * w

    def forward(self, x: torch.Tensor) -> torch.Tensor:
        return self.net(x.to(torch.float32, copy=True).div_(self.scale))


class ViewFlat(nn.Module):
    """A small view that is not a picture (a sensor's flags: the bumper's 4, the motion's 28), flattened for the
    head as it is."""

    def __init__(self, view: View, image_size: tuple[int, int] = IMAGE_SIZE, scale: float = 1.0) -> None:
        super().__init__()
        self.scale = scale
        self.features = math.prod(view.shape(image_size))

    def forward(self, x: torch.Tensor) -> torch.Tensor:
        return x.to(torch.float32, copy=True).div_(self.scale).flatten(1)


class DuelingHead(nn.Module):
    """Value and advantage streams of 512 units; Q = V + A - mean(A) (Eq. 3)."""

    reads = ("value.0", "advantage.0")
    """The layers that read the views' features (what `D3QNI2.load_grown` rearranges); every head names its own."""
    activation: type[nn.Module] = nn.ReLU

    def __init__(self, features: int, actions: int = N_ACTIONS, hidden: int = 512) -> None:
        super().__init__()
        self.value = nn.Sequential(nn.Linear(features, hidden), self.activation(), nn.Linear(hidden, 1))
        self.advantage = nn.Sequential(nn.Linear(features, hidden), self.activation(), nn.Linear(hidden, actions))

    def forward(self, features: torch.Tensor) -> torch.Tensor:
        advantage = self.advantage(features)
        return self.value(features) + advantage - advantage.mean(dim=-1, keepdim=True)


class LeakyDuelingHead(DuelingHead):
    """The dueling head with leaky ReLUs (slope 0.01) in both streams: a unit whose input is negative on every
    state still gets a gradient and can come back. Deep RL's value networks lose units to inputs that stay negative
    (dormant neurons, Sokar et al. 2023); in the advantage stream that leaves every action the same Q-value. The
    same parameters as `DuelingHead`, so a ReLU robot's weights start it."""

    activation = nn.LeakyReLU


HEADS = {"dueling": DuelingHead, "dueling_leaky": LeakyDuelingHead}
NETS = {"xie": ViewCNN, "flat": ViewFlat, "map": functools.partial(ViewCNN, convs=MAP_CONVS)}
"""What reads a view, by its `View.net`."""


class D3QNI2(nn.Module):
    """Q-values (…, 7) from one stacked image per view; `views` picks them by name (`VIEWS`), `image_size`
    is the (H, W) of the perception images they are stacked from, `scales` what each view's stack is divided by
    first (a view it does not name: 1, stacks in the network's own units)."""

    def __init__(
        self,
        views: list[str] | tuple[str, ...] = ("depth", "dirt"),
        head: str = "dueling",
        image_size: tuple[int, int] = IMAGE_SIZE,
        scales: dict[str, float] | None = None,
    ) -> None:
        super().__init__()
        unknown = [v for v in views if v not in VIEWS]
        if not views or unknown:
            raise ValueError(f"model.views: expected a non-empty list of {list(VIEWS)}, got {list(views)}")
        if not any(v in IMAGE_VIEWS for v in views):
            raise ValueError(f"model.views: needs a camera view ({', '.join(IMAGE_VIEWS)}), got {list(views)}")
        if head not in HEADS:
            raise ValueError(f"model.head: unknown head {head!r} (known: {', '.join(HEADS)})")
        self.views = tuple(views)
        scales = scales or {}
        self.cnns = nn.ModuleList([NETS[VIEWS[v].net](VIEWS[v], tuple(image_size), scales.get(v, 1.0)) for v in views])
        self.head = HEADS[head](sum(cnn.features for cnn in self.cnns))
        self.apply(_truncated_normal_)

    def load_grown(self, state: dict[str, torch.Tensor], views: tuple[str, ...] | list[str]) -> None:
        """Load the weights `state` of a D3QNI2 of the same head parameters and image size but fewer `views` (each
        one of this network's): each shared view's CNN as it is, the head as it is with zero weights on the inputs
        of the views it lacks, so that this network starts with exactly the other's Q-values (a sensor added to
        a trained robot, as Net2Net widens a trained layer; not in TorchRL, hence here)."""
        extra = [v for v in views if v not in self.views]
        if extra or len(set(views)) != len(views):
            raise ValueError(
                f"model.views: a network of views {list(views)} cannot grow into one of {list(self.views)}"
            )
        widths = dict(zip(self.views, (cnn.features for cnn in self.cnns)))
        starts = dict(zip(self.views, itertools.accumulate(widths.values(), initial=0)))
        columns = torch.cat([torch.arange(starts[v], starts[v] + widths[v]) for v in views])
        reading = {f"head.{layer}.weight" for layer in self.head.reads}
        grown = {}
        for key, value in self.state_dict().items():
            if key.startswith("cnns."):
                index, rest = key.split(".", 2)[1:]
                view = self.views[int(index)]
                source = state[f"cnns.{views.index(view)}.{rest}"] if view in views else value
            elif key in reading:  # the old columns where their views now sit, zeros for the new views
                source = torch.zeros_like(value)
                source[:, columns] = state[key]
            else:
                source = state[key]
            grown[key] = source
        self.load_state_dict(grown)

    @property
    def in_keys(self) -> list[str]:
        return [VIEWS[v].key for v in self.views]

    def forward(self, *stacks: torch.Tensor) -> torch.Tensor:
        batch = stacks[0].shape[:-3]
        features = [cnn(s.reshape(-1, *s.shape[-3:])) for cnn, s in zip(self.cnns, stacks)]
        return self.head(torch.cat(features, dim=-1)).reshape(*batch, -1)
