"""FCRN (Laina et al. 2016) and FCRNO2, its multi-task form by hard parameter sharing (paper Section III-D).

Blocks, counted as the paper's 21 for ResNet-50: the stem (conv1 + BN + ReLU + max-pool), the 16
bottlenecks (3 + 4 + 6 + 3), and the 4 up-projections; the 1x1 bridge rides with the first
up-projection and the 3x3 prediction conv with the last. FCRNO2 shares the first 21 - L blocks and
gives each task its own copy of the last L (and of the prediction conv). ResNet-18 has 13 blocks.
"""

from __future__ import annotations

import copy
import dataclasses

import torch
import torch.nn.functional as F
from torch import nn
from torch.nn.utils.fusion import fuse_conv_bn_eval
from torchvision.models.resnet import BasicBlock, Bottleneck, conv1x1

IMAGENET_MEAN = (0.485, 0.456, 0.406)
IMAGENET_STD = (0.229, 0.224, 0.225)
TASKS = ("depth", "dirt")
ENCODERS = {"resnet18": (BasicBlock, (2, 2, 2, 2)), "resnet50": (Bottleneck, (3, 4, 6, 3))}


@dataclasses.dataclass(frozen=True)
class FCRNConfig:
    """A network preset: the encoder, its width, the input and output sizes (H, W), the tasks and L."""

    encoder: str = "resnet18"
    width: float = 0.5
    input_size: tuple[int, int] = (128, 160)
    output_size: tuple[int, int] = (128, 160)
    tasks: tuple[str, ...] = TASKS
    L: int = 2
    dirt_activation: str = "sigmoid"

    def __post_init__(self) -> None:
        if self.encoder not in ENCODERS:
            raise ValueError(f"model.encoder: unknown encoder {self.encoder!r} (known: {', '.join(ENCODERS)})")
        unknown = [t for t in self.tasks if t not in TASKS]
        if not self.tasks or unknown or len(set(self.tasks)) != len(self.tasks):
            raise ValueError(f"model.tasks: expected a non-empty subset of {TASKS}, got {list(self.tasks)}")
        if self.dirt_activation not in ("sigmoid", "identity"):
            raise ValueError(f"model.dirt_activation: expected 'sigmoid' or 'identity', got {self.dirt_activation!r}")
        blocks = 1 + sum(ENCODERS[self.encoder][1]) + 4
        if not 0 <= self.L <= blocks:
            raise ValueError(f"model.L: expected 0..{blocks} task-specific blocks for {self.encoder}, got {self.L}")


PRESETS = {
    "paper": FCRNConfig("resnet50", 1.0, (228, 304), (128, 160)),
    "cpu": FCRNConfig("resnet18", 0.5, (128, 160), (128, 160)),
}
"""`paper`: Laina's ResNet-50 FCRN, 304 x 228 in, 160 x 128 out. `cpu`: a half-width ResNet-18 that
trains on a 2-core machine; its 80 x 64 decoder output is brought to 160 x 128 bilinearly."""


def resnet_blocks(encoder: str, width: float = 1.0) -> tuple[list[nn.Module], int]:
    """The stem and residual blocks of a torchvision ResNet (no weights), channels scaled by `width`.

    With width 1 these are exactly the layers of `torchvision.models.resnet18/50` before the pool.
    """
    block, layers = ENCODERS[encoder]
    base = int(64 * width)
    stem = nn.Sequential(
        nn.Conv2d(3, base, 7, 2, 3, bias=False), nn.BatchNorm2d(base), nn.ReLU(inplace=True), nn.MaxPool2d(3, 2, 1)
    )
    blocks: list[nn.Module] = [stem]
    inplanes = base
    for stage, count in enumerate(layers):
        planes, stride = base * 2**stage, 1 if stage == 0 else 2
        for k in range(count):
            downsample = None
            if k == 0 and (stride != 1 or inplanes != planes * block.expansion):
                downsample = nn.Sequential(
                    conv1x1(inplanes, planes * block.expansion, stride), nn.BatchNorm2d(planes * block.expansion)
                )
            blocks.append(block(inplanes, planes, stride if k == 0 else 1, downsample))
            inplanes = planes * block.expansion
    for m in blocks:
        for layer in m.modules():
            if isinstance(layer, nn.Conv2d):
                nn.init.kaiming_normal_(layer.weight, mode="fan_out", nonlinearity="relu")
    return blocks, inplanes


class FastUpConv(nn.Module):
    """Laina's fast up-convolution: 3x3, 2x3, 3x2 and 2x2 convs interleaved into a map twice the size."""

    def __init__(self, in_ch: int, out_ch: int) -> None:
        super().__init__()
        self.a = nn.Conv2d(in_ch, out_ch, (3, 3))
        self.b = nn.Conv2d(in_ch, out_ch, (2, 3))
        self.c = nn.Conv2d(in_ch, out_ch, (3, 2))
        self.d = nn.Conv2d(in_ch, out_ch, (2, 2))

    def forward(self, x: torch.Tensor) -> torch.Tensor:
        a = self.a(F.pad(x, (1, 1, 1, 1)))
        b = self.b(F.pad(x, (1, 1, 1, 0)))
        c = self.c(F.pad(x, (1, 0, 1, 1)))
        d = self.d(F.pad(x, (1, 0, 1, 0)))
        top = torch.stack([a, c], dim=-1).flatten(-2)
        bottom = torch.stack([b, d], dim=-1).flatten(-2)
        return torch.stack([top, bottom], dim=-2).flatten(-3, -2)


class UpProjection(nn.Module):
    """Up-projection block: (fast up-conv, BN, ReLU, 3x3 conv, BN) + (fast up-conv, BN), then ReLU."""

    def __init__(self, in_ch: int, out_ch: int, bridge: nn.Module | None = None) -> None:
        super().__init__()
        self.bridge = bridge if bridge is not None else nn.Identity()
        self.main = nn.Sequential(
            FastUpConv(in_ch, out_ch),
            nn.BatchNorm2d(out_ch),
            nn.ReLU(inplace=True),
            nn.Conv2d(out_ch, out_ch, 3, padding=1),
            nn.BatchNorm2d(out_ch),
        )
        self.project = nn.Sequential(FastUpConv(in_ch, out_ch), nn.BatchNorm2d(out_ch))

    def forward(self, x: torch.Tensor) -> torch.Tensor:
        x = self.bridge(x)
        return F.relu(self.main(x) + self.project(x))


class FCRNO2(nn.Module):
    """One RGB image in, one map per task out; the first blocks shared, the last L per task.

    `forward` takes float RGB (N, 3, H, W) in 0..1 (resized to the preset's input size when needed)
    and returns raw maps (N, 1, *output_size) per task. `predict` applies the output meaning:
    `depth` in metres, `dirt` a probability in 0..1 (sigmoid of logits, or a clamped intensity when
    `dirt_activation` is `identity`, for the paper's regression loss).
    """

    def __init__(self, config: FCRNConfig = PRESETS["cpu"]) -> None:
        super().__init__()
        self.config = config
        blocks, channels = resnet_blocks(config.encoder, config.width)
        bridge_ch = channels // 2
        bridge = nn.Sequential(nn.Conv2d(channels, bridge_ch, 1, bias=False), nn.BatchNorm2d(bridge_ch))
        widths = [bridge_ch // 2**k for k in range(5)]
        decoder = [UpProjection(widths[k], widths[k + 1], bridge if k == 0 else None) for k in range(4)]
        blocks += decoder
        split = len(blocks) - config.L
        self.shared = nn.Sequential(*blocks[:split])
        head = nn.Conv2d(widths[-1], 1, 3, padding=1)
        self.branches = nn.ModuleDict(
            {
                task: nn.Sequential(*[copy.deepcopy(b) for b in blocks[split:]], copy.deepcopy(head))
                for task in config.tasks
            }
        )
        self.register_buffer("mean", torch.tensor(IMAGENET_MEAN).view(1, 3, 1, 1), persistent=False)
        self.register_buffer("std", torch.tensor(IMAGENET_STD).view(1, 3, 1, 1), persistent=False)

    @property
    def n_blocks(self) -> int:
        return len(self.shared) + len(next(iter(self.branches.values()))) - 1

    def forward(self, rgb: torch.Tensor) -> dict[str, torch.Tensor]:
        if tuple(rgb.shape[-2:]) != self.config.input_size:
            rgb = F.interpolate(rgb, size=self.config.input_size, mode="bilinear", align_corners=False)
        features = self.shared((rgb - self.mean) / self.std)
        out = {}
        for task, branch in self.branches.items():
            y = branch(features)
            if tuple(y.shape[-2:]) != self.config.output_size:
                y = F.interpolate(y, size=self.config.output_size, mode="bilinear", align_corners=False)
            out[task] = y
        return out

    def activate(self, raw: dict[str, torch.Tensor]) -> dict[str, torch.Tensor]:
        """Raw maps to their meaning: depth in metres (>= 0), dirt in 0..1."""
        out = {}
        for task, y in raw.items():
            if task == "depth":
                out[task] = y.clamp_min(0.0)
            elif self.config.dirt_activation == "sigmoid":
                out[task] = torch.sigmoid(y)
            else:
                out[task] = y.clamp(0.0, 1.0)
        return out

    @torch.no_grad()
    def predict(self, rgb: torch.Tensor) -> dict[str, torch.Tensor]:
        """`forward` then `activate`, without gradients."""
        return self.activate(self(rgb))


class FoldedResidual(nn.Module):
    """A torchvision `BasicBlock` or `Bottleneck` in eval mode with each BN folded into the conv before it."""

    def __init__(self, block: BasicBlock | Bottleneck) -> None:
        super().__init__()
        names = [k for k in ("1", "2", "3") if hasattr(block, f"conv{k}")]
        self.convs = nn.ModuleList(
            fuse_conv_bn_eval(getattr(block, f"conv{k}"), getattr(block, f"bn{k}")) for k in names
        )
        self.downsample = None if block.downsample is None else fuse_conv_bn_eval(*block.downsample)

    def forward(self, x: torch.Tensor) -> torch.Tensor:
        identity = x if self.downsample is None else self.downsample(x)
        for conv in self.convs[:-1]:
            x = F.relu(conv(x))
        return F.relu(self.convs[-1](x) + identity)


_UPCONV_PADS = {"a": (1, 1, 1, 1), "c": (1, 0, 1, 1), "b": (1, 1, 1, 0), "d": (1, 0, 1, 0)}
"""`FastUpConv`'s kernels in `pixel_shuffle`'s order of a 2x2 output cell (top left, top right, bottom left, bottom
right) and the padding each is run with."""


class FoldedUpProjection(nn.Module):
    """An `UpProjection` in eval mode, BNs folded, its main and projection branches' fast up-convolutions run
    together and interleaved by `pixel_shuffle`. Where the input has at most `SINGLE_KERNEL_CHANNELS` channels, the
    eight kernels are one 3x3 conv (each smaller kernel set where its padding places it: 36/25 the multiply-adds, but
    one kernel launch, which is what costs at those sizes); otherwise four convs, each of the two branches' kernels
    of one shape (no extra multiply-adds: the `paper` preset's wide blocks ran slower as one conv on a CPU)."""

    SINGLE_KERNEL_CHANNELS = 64

    def __init__(self, block: UpProjection) -> None:
        super().__init__()
        bridge = block.bridge
        self.bridge = fuse_conv_bn_eval(*bridge) if isinstance(bridge, nn.Sequential) else nn.Identity()
        self.out_ch = out_ch = block.main[3].out_channels
        in_ch = block.main[0].a.in_channels
        self.single = in_ch <= self.SINGLE_KERNEL_CHANNELS
        kernels = []  # (2 out, in, kh, kw) weight and bias per kernel of `_UPCONV_PADS`, main's channels first
        for name in _UPCONV_PADS:
            parts = [fuse_conv_bn_eval(getattr(up, name), bn) for up, bn in (block.main[:2], block.project[:2])]
            kernels.append((torch.cat([p.weight for p in parts]), torch.cat([p.bias for p in parts])))
        if self.single:
            weight = kernels[0][0].new_zeros(2 * out_ch, 4, in_ch, 3, 3)
            for k, (w, _) in enumerate(kernels):
                weight[:, k, :, : w.shape[-2], : w.shape[-1]] = w
            conv = nn.Conv2d(in_ch, 8 * out_ch, 3, padding=1)
            conv.weight.data = weight.reshape(8 * out_ch, in_ch, 3, 3)
            conv.bias.data = torch.stack([b for _, b in kernels], 1).reshape(-1)
            self.ups = nn.ModuleList([conv])
        else:
            self.ups = nn.ModuleList(nn.Conv2d(in_ch, 2 * out_ch, tuple(w.shape[-2:])) for w, _ in kernels)
            for conv, (w, b) in zip(self.ups, kernels):
                conv.weight.data, conv.bias.data = w, b
        self.conv = fuse_conv_bn_eval(block.main[3], block.main[4])

    def forward(self, x: torch.Tensor) -> torch.Tensor:
        x = self.bridge(x)
        if self.single:
            cells = self.ups[0](x)
        else:
            outs = [conv(F.pad(x, pad)) for conv, pad in zip(self.ups, _UPCONV_PADS.values())]
            n, c, h, w = outs[0].shape
            cells = torch.stack(outs, 2).reshape(n, 4 * c, h, w)
        up = F.pixel_shuffle(cells, 2)
        return F.relu(self.conv(F.relu(up[:, : self.out_ch])) + up[:, self.out_ch :])


def _folded_block(block: nn.Module) -> nn.Module:
    if isinstance(block, (BasicBlock, Bottleneck)):
        return FoldedResidual(block)
    if isinstance(block, UpProjection):
        return FoldedUpProjection(block)
    if isinstance(block, nn.Sequential) and isinstance(block[0], nn.Conv2d) and isinstance(block[1], nn.BatchNorm2d):
        return nn.Sequential(fuse_conv_bn_eval(block[0], block[1]), *block[2:])  # the stem
    return copy.deepcopy(block)  # the prediction conv


def folded(model: FCRNO2) -> FCRNO2:
    """A copy of a trained FCRNO2 for inference: every BN folded into its conv (torch's `fuse_conv_bn_eval`) and each
    up-projection's eight up-convolution kernels run together (`FoldedUpProjection`: no library knows Laina's
    up-projection). The same function within float rounding (about 1e-6 of the outputs' scale); the `cpu`
    preset 1.35x faster at batch 1 on one CPU thread (`bench/fcrn_speed.py --threads 1`). Eval mode only: its BNs
    are gone."""
    copied = copy.deepcopy(model).eval()
    copied.shared = nn.Sequential(*[_folded_block(b) for b in copied.shared])
    copied.branches = nn.ModuleDict(
        {t: nn.Sequential(*[_folded_block(b) for b in br]) for t, br in copied.branches.items()}
    )
    return copied.requires_grad_(False)


def make_fcrn(preset: str = "cpu", **overrides) -> FCRNO2:
    """An FCRNO2 from a named preset with any field overridden (`L`, `tasks`, ...)."""
    if preset not in PRESETS:
        raise ValueError(f"model.preset: unknown preset {preset!r} (known: {', '.join(PRESETS)})")
    fields = {f.name for f in dataclasses.fields(FCRNConfig)}
    unknown = sorted(set(overrides) - fields)
    if unknown:
        raise ValueError(f"model.{unknown[0]}: not a model setting (known: {', '.join(sorted(fields))})")
    for key in ("tasks", "input_size", "output_size"):
        if key in overrides:
            overrides[key] = tuple(overrides[key])
    return FCRNO2(dataclasses.replace(PRESETS[preset], **overrides))
