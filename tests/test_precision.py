"""FCRNO2's `precision=auto`: bf16 only where the device runs it natively (emulated bf16 is slower than fp32),
its forward then exactly the fp32 or the bf16 one, and trained robots of bf16 perception evaluated at `auto`."""

from __future__ import annotations

from pathlib import Path

import pytest
import torch

from cleannav.evaluation.policies import CheckpointPolicy
from cleannav.fcrno2 import network
from modules.fcrn import make_fcrn


@pytest.mark.parametrize("native", [True, False])
def test_auto_is_bf16_only_where_native_and_its_forward_is_that_one(monkeypatch, native):
    monkeypatch.setattr(network, "native_bf16", lambda device_type: native)
    assert network.resolve_precision("auto", "cpu") == ("bf16" if native else "fp32")
    assert [network.resolve_precision(p, "cpu") for p in ("fp32", "bf16")] == ["fp32", "bf16"]
    model, rgb = make_fcrn("cpu", L=2).eval(), torch.rand(2, 3, 128, 160)
    with torch.no_grad():
        auto, same = (
            network.forward_at(model, rgb, "auto"),
            network.forward_at(model, rgb, "bf16" if native else "fp32"),
        )
    assert auto.keys() == same.keys() and all(torch.equal(auto[k], same[k]) for k in auto)


def test_an_unknown_precision_names_the_choices():
    with pytest.raises(ValueError, match="precision: expected one of auto, fp32, bf16, got 'fp16'"):
        network.resolve_precision("fp16", "cpu")


def test_this_machine_answers_whether_it_has_native_bf16():
    assert isinstance(network.native_bf16("cpu"), bool) and network.native_bf16("mps") is False


def test_a_robot_trained_with_bf16_perception_is_evaluated_at_auto():
    policy = CheckpointPolicy(Path(__file__).resolve().parents[1] / "pretrained" / "table1_2.pt")
    assert policy.cfg.perception.precision == "auto"
