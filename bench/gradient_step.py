"""D3QNI2's gradient step at configuration #2's batch (32): where its time goes, and what `torch.compile`
and bf16 autocast make of the Q-network's forward and backward, timed here in one process against eager fp32;
and the SAME conv as it was before 14f99e0 (an explicitly padded copy of every input) against today's (the
conv's own padding), same weights, same arithmetic.

The recipe keeps the eager fp32 step unless a variant here is faster with the same arithmetic.

    python bench/gradient_step.py [--batch 32] [--repeats 20] [--json]
"""

from __future__ import annotations

import argparse
import json
import time

import torch
import torch.nn.functional as F

from cleannav.perception import BYTE_SCALES
from modules.d3qn import D3QNI2, VIEWS, SameConv


class PaddedSameConv(SameConv):
    """The SAME conv before 14f99e0: the input padded into a new tensor, then an unpadded conv."""

    def forward(self, x: torch.Tensor) -> torch.Tensor:
        pads = []
        for size, k, s in zip(x.shape[-2:][::-1], self.kernel_size[::-1], self.stride[::-1]):
            total = max((-(-size // s) - 1) * s + k - size, 0)
            pads += [total // 2, total - total // 2]
        return F.conv2d(F.pad(x, pads), self.weight, self.bias, self.stride)


def padded_copy(qnet: D3QNI2) -> D3QNI2:
    """The same Q-network with every SAME conv padding a copy of its input (and the input's float copy)."""
    old = D3QNI2(list(qnet.views), scales=BYTE_SCALES)
    old.load_state_dict(qnet.state_dict())
    for module in old.modules():
        if isinstance(module, SameConv):
            module.__class__ = PaddedSameConv
    return old


def timed(fn, repeats: int) -> float:
    """ms a call, after two warm-up calls (the first compiles)."""
    fn()
    fn()
    began = time.perf_counter()
    for _ in range(repeats):
        fn()
    return (time.perf_counter() - began) / repeats * 1e3


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--batch", type=int, default=32)
    parser.add_argument("--repeats", type=int, default=20)
    parser.add_argument("--json", action="store_true", help="print one JSON object")
    args = parser.parse_args()
    torch.manual_seed(0)
    qnet = D3QNI2(["depth", "dirt"], scales=BYTE_SCALES)
    stacks = [torch.randint(0, 256, (args.batch, *VIEWS[v].shape()), dtype=torch.uint8) for v in ("depth", "dirt")]

    def step(model, precision: str = "fp32"):
        def run() -> None:
            model.zero_grad(set_to_none=True)
            with torch.autocast("cpu", torch.bfloat16, enabled=precision == "bf16"):
                out = model(*stacks)
            out.float().sum().backward()

        return run

    def forward(model):
        def run() -> None:
            with torch.no_grad():
                model(*stacks)

        return run

    compiled = torch.compile(qnet)
    began = time.perf_counter()
    step(compiled)()
    compile_seconds = time.perf_counter() - began
    ms = {
        "eager fp32 forward (no grad)": timed(forward(qnet), args.repeats),
        "compiled fp32 forward (no grad)": timed(forward(compiled), args.repeats),
        "eager fp32 forward+backward": timed(step(qnet), args.repeats),
        "compiled fp32 forward+backward": timed(step(compiled), args.repeats),
        "eager bf16 autocast forward+backward": timed(step(qnet, "bf16"), args.repeats),
        "eager fp32 forward+backward, padded copies (before 14f99e0)": timed(step(padded_copy(qnet)), args.repeats),
    }
    result = {
        "batch": args.batch,
        "threads": torch.get_num_threads(),
        "compile_seconds": compile_seconds,
        "ms": ms,
        "compiled_ratio": ms["eager fp32 forward+backward"] / ms["compiled fp32 forward+backward"],
        "bf16_ratio": ms["eager fp32 forward+backward"] / ms["eager bf16 autocast forward+backward"],
        "own_padding_ratio": ms["eager fp32 forward+backward, padded copies (before 14f99e0)"]
        / ms["eager fp32 forward+backward"],
    }
    if args.json:
        print(json.dumps(result))
        return
    for name, value in ms.items():
        print(f"{name}: {value:.2f} ms")
    print(
        f"compile: {compile_seconds:.1f} s; forward+backward speed-up: compiled x{result['compiled_ratio']:.2f}, "
        f"bf16 autocast x{result['bf16_ratio']:.2f} (against eager fp32, batch {args.batch}, "
        f"{result['threads']} threads); the conv's own padding against padded copies x{result['own_padding_ratio']:.2f}"
    )


if __name__ == "__main__":
    main()
