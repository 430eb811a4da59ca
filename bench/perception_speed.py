"""FCRNO2 inference as the perception transform runs it: ms per image at batch 1 and 8 and test-split
accuracy for each arithmetic the stack offers on the CPU (fp32 contiguous, fp32 channels-last, bf16
autocast channels-last, and with `--compile` the same through `torch.compile`).

A variant is kept only when it holds accuracy: test depth delta<1.25 and dirt F1 within 0.005 of fp32.

    python bench/perception_speed.py --fcrno2 runs/fcrno2_cpu_L2/checkpoint.pt --data data/fcrn10k [--compile] [--json]
"""

from __future__ import annotations

import argparse
import json
import time

import torch

from cleannav.checkpoints import load_checkpoint
from cleannav.fcrno2.dataset import load_split
from cleannav.fcrno2.losses import bce
from cleannav.fcrno2.network import CHECKPOINT_KIND, load_fcrno2
from cleannav.fcrno2.training import evaluate
from cleannav.perception import infer

TOLERANCE = 0.005


def ms_per_image(model: torch.nn.Module, batch: int, memory, precision: str, repeats: int) -> float:
    rgb = torch.rand(batch, 3, *model.config.input_size).contiguous(memory_format=memory)
    for _ in range(3):
        infer(model, rgb, precision)
    began = time.perf_counter()
    for _ in range(repeats):
        infer(model, rgb, precision)
    return (time.perf_counter() - began) / repeats / batch * 1e3


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--fcrno2", required=True, help="a trained FCRNO2 checkpoint")
    parser.add_argument("--data", required=True, help="a dataset folder with a test split")
    parser.add_argument("--repeats", type=int, default=30)
    parser.add_argument("--compile", action="store_true", help="also time torch.compile variants")
    parser.add_argument("--json", action="store_true", help="print one JSON object")
    args = parser.parse_args()
    test = load_split(args.data, "test")
    threshold = load_checkpoint(args.fcrno2, CHECKPOINT_KIND, ("config",))["config"]["loss"]["dirt_threshold"]
    variants = {
        "fp32": (torch.contiguous_format, "fp32", False),
        "fp32_channels_last": (torch.channels_last, "fp32", False),
        "bf16_channels_last": (torch.channels_last, "bf16", False),
    }
    if args.compile:
        variants.update(
            {
                "fp32_channels_last_compiled": (torch.channels_last, "fp32", True),
                "bf16_channels_last_compiled": (torch.channels_last, "bf16", True),
            }
        )
    rows = {}
    for name, (memory, precision, compiled) in variants.items():
        model = load_fcrno2(args.fcrno2).to(memory_format=memory).requires_grad_(False)
        net = torch.compile(model) if compiled else model
        net.config, net.activate = model.config, model.activate
        metrics = evaluate(model, test, torch.device("cpu"), bce, threshold, precision=precision)
        rows[name] = {
            "ms_batch1": ms_per_image(net, 1, memory, precision, args.repeats),
            "ms_batch8": ms_per_image(net, 8, memory, precision, args.repeats),
            "test_delta1": metrics["depth/delta1"],
            "test_f1": metrics["dirt/f1"],
        }
    base = rows["fp32"]
    for row in rows.values():
        row["holds_accuracy"] = (
            abs(row["test_delta1"] - base["test_delta1"]) <= TOLERANCE
            and abs(row["test_f1"] - base["test_f1"]) <= TOLERANCE
        )
        row["speedup_batch8"] = base["ms_batch8"] / row["ms_batch8"]
    if args.json:
        print(json.dumps({"threads": torch.get_num_threads(), "variants": rows}))
        return
    print(f"FCRNO2 inference, {torch.get_num_threads()} threads, {len(test)} test frames (tolerance {TOLERANCE}):")
    for name, r in rows.items():
        print(
            f"  {name:30s} {r['ms_batch1']:6.2f} ms (batch 1) {r['ms_batch8']:6.2f} ms "
            f"(batch 8, x{r['speedup_batch8']:.2f})  delta1 {r['test_delta1']:.4f}  F1 {r['test_f1']:.4f}  "
            f"{'holds' if r['holds_accuracy'] else 'LOSES accuracy'}"
        )


if __name__ == "__main__":
    main()
