"""FCRNO2: shapes for every preset and L, shared vs duplicated parameters, the up-projection, the folded form."""

from __future__ import annotations

import pytest
import torch

from modules.fcrn import PRESETS, FastUpConv, FoldedUpProjection, UpProjection, folded, make_fcrn


@pytest.mark.parametrize(
    "preset,L",
    [
        ("cpu", 0),
        ("cpu", 1),
        ("cpu", 2),
        ("cpu", 3),
        ("cpu", 10),
        ("cpu", 13),
        ("paper", 1),
        ("paper", 2),
        ("paper", 3),
        ("paper", 10),
    ],
)
def test_shapes_for_every_preset_and_L(preset, L):
    model = make_fcrn(preset, L=L).eval()
    h, w = PRESETS[preset].input_size
    with torch.no_grad():
        out = model(torch.rand(2, 3, h, w))
    assert set(out) == {"depth", "dirt"}
    assert all(v.shape == (2, 1, 128, 160) for v in out.values())
    assert model.n_blocks == (21 if preset == "paper" else 13)
    assert len(model.branches["depth"]) == L + 1  # L blocks and the prediction conv


def test_input_of_another_size_is_resized():
    model = make_fcrn("cpu").eval()
    with torch.no_grad():
        assert model(torch.rand(1, 3, 64, 80))["depth"].shape == (1, 1, 128, 160)


def test_shared_layers_are_one_tensor_and_task_layers_two():
    model = make_fcrn("cpu", L=2)
    shared = dict(model.shared.named_parameters())
    depth, dirt = dict(model.branches["depth"].named_parameters()), dict(model.branches["dirt"].named_parameters())
    assert depth.keys() == dirt.keys()
    assert all(depth[k].data_ptr() != dirt[k].data_ptr() and depth[k].shape == dirt[k].shape for k in depth)
    all_params = {p.data_ptr() for p in model.parameters()}
    assert len(all_params) == len(shared) + len(depth) + len(dirt)
    total = sum(p.numel() for p in model.parameters())
    assert total == sum(p.numel() for p in shared.values()) + 2 * sum(p.numel() for p in depth.values())
    assert "0.0.weight" in shared  # the stem's conv1 lives once, in the shared trunk


def test_more_task_blocks_means_more_parameters():
    sizes = [sum(p.numel() for p in make_fcrn("cpu", L=L).parameters()) for L in (1, 2, 3)]
    assert sizes[0] < sizes[1] < sizes[2]


@pytest.mark.parametrize("task", ["depth", "dirt"])
def test_single_task_variant(task):
    model = make_fcrn("cpu", tasks=[task]).eval()
    with torch.no_grad():
        assert set(model(torch.rand(1, 3, 128, 160))) == {task}


def test_predict_gives_metres_and_probabilities():
    model = make_fcrn("cpu").eval()
    out = model.predict(torch.rand(1, 3, 128, 160))
    assert out["depth"].min() >= 0 and 0 <= out["dirt"].min() and out["dirt"].max() <= 1


def test_fast_up_convolution_doubles_the_size():
    assert FastUpConv(8, 4)(torch.rand(2, 8, 5, 7)).shape == (2, 4, 10, 14)
    assert UpProjection(8, 4)(torch.rand(2, 8, 5, 7)).shape == (2, 4, 10, 14)


def test_fast_up_convolution_interleaves_its_four_convs():
    up = FastUpConv(1, 1)
    for conv, value in ((up.a, 1.0), (up.b, 2.0), (up.c, 3.0), (up.d, 4.0)):
        torch.nn.init.zeros_(conv.weight)
        torch.nn.init.constant_(conv.bias, value)
    y = up(torch.zeros(1, 1, 2, 2))[0, 0]
    assert y.tolist() == [[1, 3, 1, 3], [2, 4, 2, 4], [1, 3, 1, 3], [2, 4, 2, 4]]


def _trained_like(model: torch.nn.Module) -> torch.nn.Module:
    """Random BN statistics and affine parameters, as training leaves them (fresh ones fold to the identity)."""
    generator = torch.Generator().manual_seed(0)
    for bn in model.modules():
        if isinstance(bn, torch.nn.BatchNorm2d):
            for tensor, low, high in ((bn.running_mean, -0.5, 0.5), (bn.running_var, 0.5, 2.0), (bn.weight, 0.5, 1.5)):
                tensor.data = low + (high - low) * torch.rand(tensor.shape, generator=generator)
            bn.bias.data = torch.rand(bn.bias.shape, generator=generator) - 0.5
    return model.eval()


@pytest.mark.parametrize("preset,L", [("cpu", 0), ("cpu", 2), ("cpu", 13), ("paper", 2)])
def test_the_folded_network_computes_the_same_maps(preset, L):
    model = _trained_like(make_fcrn(preset, L=L))
    fast = folded(model)
    x = torch.rand(2, 3, *PRESETS[preset].input_size)
    with torch.no_grad():
        want, got = model(x), fast(x)
    for task in want:
        assert torch.allclose(got[task], want[task], rtol=1e-4, atol=1e-4 * float(want[task].abs().max()))
    assert not any(isinstance(m, torch.nn.BatchNorm2d) for m in fast.modules())
    assert any(isinstance(m, torch.nn.BatchNorm2d) for m in model.modules())  # the original is left as it was


@pytest.mark.parametrize("in_ch", [8, 128])
def test_a_folded_up_projection_runs_its_kernels_together_and_interleaves_them_the_same(in_ch):
    block = _trained_like(UpProjection(in_ch, 4))
    fast = FoldedUpProjection(block)
    assert len(fast.ups) == (1 if in_ch <= FoldedUpProjection.SINGLE_KERNEL_CHANNELS else 4)
    x = torch.rand(1, in_ch, 3, 5)
    with torch.no_grad():
        assert torch.allclose(fast(x), block(x), atol=1e-5)


def test_bad_model_settings_are_clear():
    with pytest.raises(ValueError, match="model.L: expected 0..13"):
        make_fcrn("cpu", L=14)
    with pytest.raises(ValueError, match="model.preset: unknown preset 'huge'"):
        make_fcrn("huge")
    with pytest.raises(ValueError, match="model.tasks"):
        make_fcrn("cpu", tasks=["normals"])
    with pytest.raises(ValueError, match="model.depth: not a model setting"):
        make_fcrn("cpu", depth=3)
