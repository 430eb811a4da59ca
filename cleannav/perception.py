"""Perception as TorchRL transforms (Sections III-C, III-F): FCRNO2 on `pixels`, or the env's ground
truth, then depth prepared as Xie et al., the dirt image cropped to its bottom 60 %, and stacks of 4.

The images leave this chain as uint8 (depth: metres / 5 x 85, i.e. 5.9 cm steps up to 15 m; dirt:
x 255), so the replay buffer stores bytes; the Q-network divides by the same scales. The robot's own sensor views
(not the paper's) are small uint8 frames stacked the same way: `bumper`, the env's `contact` flag as a 1 x 1
frame; `motion`, its wheel command as 1 x 7 flags.
"""

from __future__ import annotations

import dataclasses

import torch
from tensordict import TensorDictBase
from torchrl.data import Bounded, Composite, Unbounded
from torchrl.envs import CatFrames, Compose, Crop, RenameTransform, Transform

from cleannav.fcrno2.network import forward_at, load_fcrno2
from envs.robot import ACTIONS
from modules.d3qn import FRAMES, IMAGE_SIZE, IMAGE_VIEWS, VIEWS, dirt_rows
from modules.fcrn import folded

DEPTH_SCALE_M = 5.0
"""Xie et al. feed depth as metres / 5."""
BYTE_SCALES = {"depth": 85.0, "dirt": 255.0, "bumper": 1.0, "motion": 1.0, "map": 255.0}
"""Each view's bytes per unit, which the Q-network divides by (`modules.d3qn.D3QNI2`'s `scales`): depth 85 per
metres / 5, dirt 255 per unit of the 0..1 image, the sensors' flags 1, the map's layers 255 (0 or 255 a pixel)."""
DEPTH_M_PER_BYTE = DEPTH_SCALE_M / BYTE_SCALES["depth"]
"""Metres per byte of the depth view."""
MIN_DEPTH = 0.4
"""Xie et al. zero depth closer than 0.4 m (the Kinect's blind range)."""
PERCEPTIONS = ("fcrno2", "ground_truth")


def infer(model: torch.nn.Module, rgb: torch.Tensor, precision: str = "fp32") -> dict[str, torch.Tensor]:
    """FCRNO2's activated outputs (fp32) for a batch of RGB in 0..1, in inference mode, the forward at
    `precision` (`cleannav.fcrno2.network.PRECISIONS`)."""
    with torch.inference_mode():
        return model.activate(forward_at(model, rgb, precision))


class FCRNO2Perception(Transform):
    """Runs a frozen FCRNO2 (eval mode, no grad) on `pixels`, on reset observations too, in its folded form
    (`modules.fcrn.folded`: the same function within float rounding, 1.35x faster at batch 1 on one CPU thread).

    Writes `depth` (1, H, W) in metres and `dirt` (1, H, W) in 0..1 at the network's output size
    (160 x 128 for both presets, whatever the camera's size), each that the network has (a single-task
    FCRN writes its one), the forward at `precision` (fp32 or bf16). Leading batch dims are flattened into
    one forward, so on top of a `ParallelEnv` it runs once for all workers.
    """

    def __init__(self, model: torch.nn.Module, device: str | torch.device = "cpu", precision: str = "fp32") -> None:
        super().__init__(in_keys=["pixels"], out_keys=list(model.config.tasks))
        self.device, self.precision = torch.device(device), precision
        self.memory = torch.channels_last if self.device.type == "cpu" else torch.contiguous_format
        self.model = folded(model).to(self.device, memory_format=self.memory)
        self.size = tuple(model.config.output_size)

    def _call(self, td: TensorDictBase, rows: torch.Tensor | None = None) -> TensorDictBase:
        """`rows` (a mask over the flattened batch): the images to run on; the others' maps are left at zero."""
        pixels = td.get("pixels")
        batch = pixels.shape[:-3]
        flat = pixels.reshape(-1, *pixels.shape[-3:])
        rgb = (flat if rows is None else flat[rows]).to(self.device).permute(0, 3, 1, 2).float().div_(255)
        out = infer(self.model, rgb.contiguous(memory_format=self.memory), self.precision)
        for key in self.out_keys:
            maps = out[key].to(pixels.device)
            if rows is not None:
                maps = maps.new_zeros((len(flat), *maps.shape[1:])).index_copy_(0, rows.nonzero()[:, 0], maps)
            td.set(key, maps.reshape(*batch, 1, *self.size))
        return td

    def _step(self, tensordict: TensorDictBase, next_tensordict: TensorDictBase) -> TensorDictBase:
        """A partial step of a batch of envs (TorchRL's `_step` mask: runs that have ended are not stepped) runs
        FCRNO2 on the stepped envs' images only."""
        stepped = tensordict.get("_step", None)
        if stepped is None or bool(stepped.all()):
            return self._call(next_tensordict)
        return self._call(next_tensordict, stepped.reshape(-1))

    def _reset(self, td: TensorDictBase, td_reset: TensorDictBase) -> TensorDictBase:
        return self._call(td_reset)

    def transform_observation_spec(self, spec: Composite) -> Composite:
        device, shape = spec.device, (*spec.shape, 1, *self.size)
        if "depth" in self.out_keys:
            spec["depth"] = Unbounded(shape, dtype=torch.float32, device=device)
        if "dirt" in self.out_keys:
            spec["dirt"] = Bounded(0.0, 1.0, shape, dtype=torch.float32, device=device)
        return spec


class ToBytes(Transform):
    """Depth as Xie feeds it (below 0.4 m set to 0, metres / 5) and dirt, each of `views` quantised to uint8."""

    def __init__(self, min_depth: float = MIN_DEPTH, views: tuple[str, ...] = ("depth", "dirt")) -> None:
        super().__init__(in_keys=list(views), out_keys=list(views))
        self.min_depth = min_depth

    def _call(self, td: TensorDictBase) -> TensorDictBase:
        if "depth" in self.in_keys:
            depth = td.get("depth")
            depth = torch.where(depth < self.min_depth, torch.zeros_like(depth), depth) / DEPTH_SCALE_M
            td.set("depth", (depth * BYTE_SCALES["depth"]).round().clamp(0, 255).to(torch.uint8))
        if "dirt" in self.in_keys:
            td.set("dirt", (td.get("dirt") * BYTE_SCALES["dirt"]).round().clamp(0, 255).to(torch.uint8))
        return td

    def _reset(self, td: TensorDictBase, td_reset: TensorDictBase) -> TensorDictBase:
        return self._call(td_reset)

    def transform_observation_spec(self, spec: Composite) -> Composite:
        for key in self.in_keys:
            spec[key] = Bounded(0, 255, spec[key].shape, dtype=torch.uint8, device=spec.device)
        return spec


def bumper_flags(contact: torch.Tensor) -> torch.Tensor:
    """The `bumper` view's frame (..., 1, 1, 1) from the env's `contact` flag (..., 1)."""
    return contact[..., None, None].to(torch.uint8)


_ACTION_VALUES = torch.tensor(ACTIONS, dtype=torch.float32)


def motion_flags(velocity: torch.Tensor) -> torch.Tensor:
    """The `motion` view's frame (..., 1, 1, 7) from the env's command `velocity` (..., 2) = (v, w): flag i is
    set where the v (actions 0-1) or w (actions 2-6) that action i sets is the one in force."""
    values = _ACTION_VALUES.to(velocity.device)
    v, w = velocity[..., :1], velocity[..., 1:]
    flags = torch.cat([torch.isclose(v, values[:2], atol=1e-4), torch.isclose(w, values[2:], atol=1e-4)], -1)
    return flags[..., None, None, :].to(torch.uint8)


SENSOR_FRAMES = {"bumper": ("contact", bumper_flags), "motion": ("velocity", motion_flags)}
"""The robot's own sensor views: the env key each is read from and its uint8 frame (`modules.d3qn.VIEWS`)."""


class SensorFrame(Transform):
    """One of the robot's own sensors (`SENSOR_FRAMES`) as its view's uint8 frame, for CatFrames to stack
    (a reshape and a cast or comparison; written here as one small transform rather than several of TorchRL's)."""

    def __init__(self, view: str) -> None:
        key, self.encode = SENSOR_FRAMES[view]
        super().__init__(in_keys=[key], out_keys=[view])
        self.view = view

    def _call(self, td: TensorDictBase) -> TensorDictBase:
        return td.set(self.view, self.encode(td.get(self.in_keys[0])))

    def _reset(self, td: TensorDictBase, td_reset: TensorDictBase) -> TensorDictBase:
        return self._call(td_reset)

    def transform_observation_spec(self, spec: Composite) -> Composite:
        frame = VIEWS[self.view].shape()[1:]
        spec[self.view] = Bounded(0, 1, (*spec.shape, 1, *frame), dtype=torch.uint8, device=spec.device)
        return spec


def perception_size(perception: str, fcrno2: torch.nn.Module | None, image_size: tuple[int, int]) -> tuple[int, int]:
    """(H, W) of the depth and dirt images a perception hands on: FCRNO2's output size, or the camera's."""
    return tuple(fcrno2.config.output_size) if perception == "fcrno2" and fcrno2 is not None else tuple(image_size)


def perception_transforms(
    perception: str,
    fcrno2: torch.nn.Module | None = None,
    device: str | torch.device = "cpu",
    image_size: tuple[int, int] = IMAGE_SIZE,
    precision: str = "fp32",
    views: tuple[str, ...] | list[str] = ("depth", "dirt"),
) -> Compose:
    """The chain from the env's observations to the stacks of `views`: `depth_stack` (4, H, W) and `dirt_stack`
    (4, h, W), h the bottom 60 % of the rows; (4, 128, 160) and (4, 77, 160) at the paper's sizes.

    `fcrno2`: the paper's pipeline on `pixels` (H, W its output size); a single-task FCRN serves a Q-network of its
    one view (a dirt-only FCRN for #8). `ground_truth`: the env's `depth_gt` / `dirt_gt` at the camera's
    `image_size` through the same preparation, crop and stacks (a privileged upper bound; how Xie et al.
    trained). `bumper` in `views` adds `bumper_stack` (4, 1, 1), the last 4 steps' contact flags; `motion` adds
    `motion_stack` (4, 1, 7), the last 4 steps' wheel commands as flags (`motion_flags`). CatFrames keeps
    the newest frame last and fills the stack with the first frame after a reset.
    """
    sensors = tuple(v for v in views if v in SENSOR_FRAMES)
    views = tuple(v for v in IMAGE_VIEWS if v in views)
    if perception not in PERCEPTIONS:
        raise ValueError(f"perception: unknown perception {perception!r} (known: {', '.join(PERCEPTIONS)})")
    if perception == "fcrno2":
        if fcrno2 is None:
            raise ValueError("perception: 'fcrno2' needs a trained FCRNO2 (perception.checkpoint)")
        missing = [v for v in views if v not in fcrno2.config.tasks]
        if missing:
            raise ValueError(
                f"perception.checkpoint: its FCRN predicts {', '.join(fcrno2.config.tasks)} only, but "
                f"model.views asks for {', '.join(missing)}"
            )
        first: Transform = FCRNO2Perception(fcrno2, device, precision)
    else:
        first = RenameTransform([f"{v}_gt" for v in views], list(views), create_copy=True)
    h, w = perception_size(perception, fcrno2, image_size)
    chain = [first, ToBytes(views=views)]
    if "dirt" in views:
        # torchrl 0.15's Crop hands (w, h) to torchvision's crop(top, left, height, width): the
        # rows go in `w`. tests/test_d3qn.py::test_crop_keeps_the_bottom_77_rows_and_depth_is_xies checks them.
        chain.append(Crop(dirt_rows(h), w, top=h - dirt_rows(h), left=0, in_keys=["dirt"]))
    chain += [SensorFrame(v) for v in sensors]
    views += sensors
    chain += [CatFrames(N=FRAMES, dim=-3, in_keys=[v], out_keys=[VIEWS[v].key]) for v in views]
    return Compose(*chain)


@dataclasses.dataclass(frozen=True)
class Perception:
    """What turns the env's observations into the Q-network's stacks: the perception's `name` (fcrno2 or
    ground_truth), its FCRNO2 `model` (None for ground truth), where and at what `precision` it runs, and the
    `views` to stack (`perception_transforms`)."""

    name: str = "ground_truth"
    model: torch.nn.Module | None = None
    device: str | torch.device = "cpu"
    precision: str = "fp32"
    views: tuple[str, ...] = ("depth", "dirt")

    def transforms(self, camera_size: tuple[int, int]) -> Compose:
        """The chain for a camera of (H, W) `camera_size`."""
        return perception_transforms(self.name, self.model, self.device, camera_size, self.precision, self.views)


def load_perception_model(perception, device: str | torch.device):
    """The FCRNO2 a perception config (`perception=fcrno2` with its `checkpoint`) needs; None for ground truth."""
    if perception.name != "fcrno2":
        return None
    if not perception.get("checkpoint"):
        raise ValueError("perception.checkpoint: perception 'fcrno2' needs the path of a trained FCRNO2 checkpoint")
    return load_fcrno2(perception.checkpoint, device)
