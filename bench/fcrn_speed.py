"""FCRNO2 speed on this machine: inference ms per image at batch 1 and 8, and training images/s.

Both presets run in this process (channels-last fp32 on the CPU, as the training recipe uses), so
the `cpu` preset is also given as a speed-up over the `paper` preset; the `cpu` preset's inference at batch 8
and training are also timed in bf16 autocast (`precision=bf16`), beside what `precision=auto` picks on this
machine (bf16 only where it is native). Each preset's inference is also timed as perception runs it, folded
(`modules.fcrn.folded`: BNs in the convs, the up-projections' kernels run together), against the plain network in
turn, at batch 1 and 8. Target: `cpu` at <= 15 ms per image at batch 1.

    python bench/fcrn_speed.py [--presets cpu paper] [--repeats 20] [--train-steps 5] [--threads N]
"""

from __future__ import annotations

import argparse
import time

import torch

from cleannav.fcrno2.network import forward_at, native_bf16, resolve_precision
from modules.fcrn import PRESETS, folded, make_fcrn


def _memory(device: torch.device) -> torch.memory_format:
    return torch.channels_last if device.type == "cpu" else torch.contiguous_format


def _inputs(preset: str, batch: int, device: torch.device) -> torch.Tensor:
    return torch.rand(batch, 3, *PRESETS[preset].input_size, device=device).to(memory_format=_memory(device))


def _model(preset: str, device: torch.device) -> torch.nn.Module:
    return make_fcrn(preset, L=2).to(device, memory_format=_memory(device))


@torch.no_grad()
def inference_ms(preset: str, batch: int, repeats: int, device: torch.device, precision: str = "fp32") -> float:
    model, x = _model(preset, device).eval(), _inputs(preset, batch, device)
    for _ in range(2):
        forward_at(model, x, precision)
    began = time.perf_counter()
    for _ in range(repeats):
        forward_at(model, x, precision)
    if device.type == "cuda":
        torch.cuda.synchronize()
    return (time.perf_counter() - began) / repeats / batch * 1e3


@torch.no_grad()
def folded_ms(preset: str, batch: int, repeats: int, device: torch.device) -> tuple[float, float]:
    """ms per image of the plain and the folded network, timed in alternating rounds (the median round each)."""
    plain = _model(preset, device).eval()
    models, x = (plain, folded(plain).to(memory_format=_memory(device))), _inputs(preset, batch, device)
    rounds: tuple[list[float], list[float]] = ([], [])
    per_round = max(1, repeats // 5)
    for _ in range(5):
        for model, times in zip(models, rounds):
            model(x)
            began = time.perf_counter()
            for _ in range(per_round):
                model(x)
            if device.type == "cuda":
                torch.cuda.synchronize()
            times.append((time.perf_counter() - began) / per_round / batch * 1e3)
    return tuple(sorted(times)[len(times) // 2] for times in rounds)


def train_images_per_s(preset: str, steps: int, device: torch.device, precision: str = "fp32") -> float:
    """Training images/s at batch 16, the forward in fp32 or bf16 autocast (`optim.precision`)."""
    model, x = _model(preset, device).train(), _inputs(preset, 16, device)
    optimizer = torch.optim.Adam(model.parameters(), lr=5e-5)

    def step() -> None:
        loss = sum(y.abs().mean() for y in forward_at(model, x, precision).values())
        optimizer.zero_grad()
        loss.backward()
        optimizer.step()

    step()
    began = time.perf_counter()
    for _ in range(steps):
        step()
    if device.type == "cuda":
        torch.cuda.synchronize()
    return steps * 16 / (time.perf_counter() - began)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--presets", nargs="+", default=["cpu", "paper"])
    parser.add_argument("--repeats", type=int, default=20)
    parser.add_argument("--train-steps", type=int, default=5)
    parser.add_argument("--device", default="cpu")
    parser.add_argument("--threads", type=int, default=None, help="torch threads (default: torch's)")
    args = parser.parse_args()
    if args.threads:
        torch.set_num_threads(args.threads)
    device = torch.device(args.device)
    print(f"device {device}, {torch.get_num_threads()} threads")
    rows = {}
    for preset in args.presets:
        repeats = args.repeats if preset == "cpu" else max(2, args.repeats // 5)
        rows[preset] = (
            inference_ms(preset, 1, repeats, device),
            inference_ms(preset, 8, repeats, device),
            train_images_per_s(preset, args.train_steps if preset == "cpu" else 2, device),
        )
        b1, b8, train = rows[preset]
        print(
            f"{preset:6s} infer {b1:7.1f} ms/image (batch 1) {b8:7.1f} ms/image (batch 8)   "
            f"train {train:6.1f} images/s (batch 16)"
        )
    for preset in rows:
        for batch in (1, 8):
            plain, fold = folded_ms(preset, batch, args.repeats if preset == "cpu" else 5, device)
            print(
                f"{preset:6s} folded {fold:7.1f} ms/image against plain {plain:7.1f} (batch {batch}): "
                f"x{plain / fold:.2f}"
            )
    if "cpu" in rows and "paper" in rows:
        print(
            f"cpu preset speed-up over paper: inference x{rows['paper'][0] / rows['cpu'][0]:.1f} (batch 1), "
            f"training x{rows['cpu'][2] / rows['paper'][2]:.1f}"
        )
    if "cpu" in rows:
        print(f"target: cpu preset <= 15 ms/image at batch 1: {'met' if rows['cpu'][0] <= 15 else 'NOT met'}")
        bf16 = train_images_per_s("cpu", args.train_steps, device, "bf16")
        print(f"cpu preset training in bf16 autocast: {bf16:.1f} images/s (x{bf16 / rows['cpu'][2]:.2f} over fp32)")
        b8 = inference_ms("cpu", 8, args.repeats, device, "bf16")
        print(
            f"cpu preset inference in bf16 autocast: {b8:.1f} ms/image at batch 8 (x{rows['cpu'][1] / b8:.2f} over "
            f"fp32); native bf16 here: {native_bf16(device.type)}, so precision=auto runs "
            f"{resolve_precision('auto', device.type)}"
        )


if __name__ == "__main__":
    main()
