"""FCRNO2 training: a smoke run that checkpoints and resumes, and clear errors for bad checkpoints."""

from __future__ import annotations

import json
from pathlib import Path

import pytest
import torch
from hydra import compose, initialize_config_dir

from cleannav.checkpoints import CheckpointError, save_checkpoint
from cleannav.fcrno2.dataset import CollectConfig, collect, load_split
from cleannav.fcrno2.network import load_fcrno2
from cleannav.fcrno2.training import train_fcrno2, variant_samples
from cleannav.files import read_png
from modules.fcrn import make_fcrn
from tests.recipe_runner import run_here

CONFIG_DIR = str(Path(__file__).resolve().parents[1] / "recipes" / "config")


def config(**overrides):
    with initialize_config_dir(config_dir=CONFIG_DIR, version_base=None):
        return compose("train_fcrno2", overrides=[f"{k}={v}" for k, v in overrides.items()])


@pytest.fixture(scope="module")
def data(tmp_path_factory):
    root = tmp_path_factory.mktemp("fcrn") / "data"
    import yaml

    from tests.conftest import TINY

    world = root.parent / "tiny.yaml"
    world.write_text(yaml.safe_dump(TINY))
    cfg = CollectConfig(
        frames=20,
        width=40,
        height=32,
        label_width=40,
        label_height=32,
        train_world=str(world),
        test_world=str(world),
        trajectory_steps=8,
        every=2,
        val_fraction=0.2,
        test_fraction=0.2,
        random_layouts=0.5,
        procedural_rooms=0.0,
        unseen_rooms=1,
        seed=0,
    )
    return collect(cfg, root, progress=False)


def test_training_smoke_checkpoint_and_resume(data, tmp_path):
    out = tmp_path / "run"
    common = dict(data=data, out=out, **{"logger.backend": "csv", "optim.batch_size": 4, "log_images": 2})
    first = train_fcrno2(config(**common, **{"optim.epochs": 1}))
    assert first["epochs"] == 1 and "depth/delta1" in first["test"] and "dirt/spot_recall" in first["test"]
    assert json.loads((out / "metrics.json").read_text())["epochs"] == 1
    assert list((out / "images").glob("val_samples_*.png"))
    with pytest.raises(FileExistsError, match="pass resume=true"):
        train_fcrno2(config(**common, **{"optim.epochs": 2}))
    second = train_fcrno2(config(**common, **{"optim.epochs": 2, "resume": True}))
    state = torch.load(out / "checkpoint.pt", weights_only=True)
    assert second["epochs"] == 2 and [h["epoch"] for h in state["history"]] == [1, 2]
    model = load_fcrno2(out / "checkpoint.pt")
    assert model.config.L == 2 and model.config.tasks == ("depth", "dirt") and not model.training
    with pytest.raises(CheckpointError, match=r"checkpoint\.pt: config\.fcrn\.L is 2 in the checkpoint but 3 now"):
        train_fcrno2(config(**common, **{"optim.epochs": 3, "resume": True, "fcrn.L": 3}))


def test_bf16_training_from_the_memmap_follows_fp32_in_ram(data, tmp_path):
    """bf16 autocast (reading batches from the memmap) and fp32 (the split in RAM) start from the same
    weights and batches: their first epoch's losses agree to a few percent, and neither is NaN."""
    runs = {}
    for precision, in_ram in (("fp32", True), ("bf16", False)):
        train_fcrno2(
            config(
                data=data,
                out=tmp_path / precision,
                **{
                    "optim.precision": precision,
                    "data_in_ram": in_ram,
                    "optim.epochs": 1,
                    "optim.batch_size": 4,
                    "logger.backend": "none",
                },
            )
        )
        runs[precision] = torch.load(tmp_path / precision / "checkpoint.pt", weights_only=True)["history"][0]
    for key in ("train/depth/loss", "train/dirt/loss"):
        assert runs["bf16"][key] == pytest.approx(runs["fp32"][key], rel=0.05)
        assert runs["bf16"][key] != runs["fp32"][key]


def test_resume_without_checkpoint_is_clear(data, tmp_path):
    with pytest.raises(CheckpointError, match="checkpoint.pt: checkpoint not found"):
        train_fcrno2(config(data=data, out=tmp_path, resume=True, **{"logger.backend": "none"}))


def test_paper_dirt_loss_trains_an_intensity_head(data, tmp_path):
    result = train_fcrno2(
        config(
            data=data,
            out=tmp_path,
            **{"dirt_loss": "berhu", "optim.epochs": 1, "optim.batch_size": 8, "logger.backend": "none"},
        )
    )
    assert load_fcrno2(tmp_path / "checkpoint.pt").config.dirt_activation == "identity"
    assert result["val"]["dirt/loss"] >= 0


def test_bad_checkpoints_are_clear(tmp_path):
    missing = tmp_path / "none.pt"
    with pytest.raises(CheckpointError, match="none.pt: checkpoint not found"):
        load_fcrno2(missing)
    garbage = tmp_path / "garbage.pt"
    garbage.write_bytes(b"definitely not a checkpoint")
    with pytest.raises(CheckpointError, match="garbage.pt: not a readable checkpoint"):
        load_fcrno2(garbage)
    foreign = save_checkpoint(tmp_path / "foreign.pt", {"kind": "d3qn", "model": {}})
    with pytest.raises(CheckpointError, match="foreign.pt: kind is 'd3qn', expected a 'fcrno2'"):
        load_fcrno2(foreign)
    good = save_checkpoint(
        tmp_path / "good.pt", {"kind": "fcrno2", "model_config": {"encoder": "resnet18"}, "model": {}}
    )
    with pytest.raises(CheckpointError, match="field 'model_config' is not a valid"):
        load_fcrno2(good)
    truncated = tmp_path / "truncated.pt"
    from cleannav.fcrno2.network import model_config_dict
    from modules.fcrn import make_fcrn

    model = make_fcrn("cpu")
    save_checkpoint(
        truncated, {"kind": "fcrno2", "model_config": model_config_dict(model), "model": model.state_dict()}
    )
    truncated.write_bytes(truncated.read_bytes()[:1000])
    with pytest.raises(CheckpointError, match="truncated.pt: not a readable checkpoint"):
        load_fcrno2(truncated)
    wrong = save_checkpoint(
        tmp_path / "wrong.pt",
        {"kind": "fcrno2", "model_config": model_config_dict(model), "model": make_fcrn("cpu", L=3).state_dict()},
    )
    with pytest.raises(CheckpointError, match="field 'model' does not fit"):
        load_fcrno2(wrong)


def test_ablation_recipe_writes_table_and_loss_curves(data, tmp_path):

    out = run_here(
        "ablate_fcrno2",
        f"data={data}",
        f"out={tmp_path}",
        "~variants.L2",
        "~variants.L3",
        "~variants.L10",
        "~variants.depth_only",
        "train.optim.epochs=1",
        "+train.optim.batch_size=8",
        "+train.logger.backend=none",
    )
    assert out.returncode == 0, out.stderr[-2000:]
    table = (tmp_path / "table.md").read_text()
    assert "| L1 |" in table and "| dirt_only |" in table
    results = json.loads((tmp_path / "results.json").read_text())
    assert "depth/delta1" in results["L1"]["test"] and "depth/delta1" not in results["dirt_only"]["test"]
    assert (tmp_path / "loss_depth.png").stat().st_size > 0 and (tmp_path / "loss_dirt.png").stat().st_size > 0
    samples = read_png(tmp_path / "samples.png")  # Fig. 8: columns RGB, truth, L1, dirt_only; 2 rows a frame
    h, w = load_split(data, "test")["depth"].shape[-2:]
    frames = min(3, load_split(data, "test").batch_size[0])
    assert samples.shape == (28 + frames * 2 * h + (frames - 1) * 8, 4 * w, 3)
    depth_row = samples[28 + h : 28 + 2 * h]
    assert (depth_row[:, 3 * w :] == 255).all() and (depth_row[:, 2 * w : 3 * w] < 255).any()  # dirt_only: no depth


def test_variant_samples_pick_the_frames_with_the_most_dirt(data):
    split = load_split(data, "test")
    model = make_fcrn("cpu", output_size=tuple(split["depth"].shape[-2:]))
    grid = variant_samples({"L2": model}, split, 0.1, count=1)
    dirt = (split["dirt"].float() / 255 > 0.1).sum((1, 2, 3))
    h, w = split["depth"].shape[-2:]
    truth = (grid[28 : 28 + h, w : 2 * w, 0] == 255).sum()
    assert dirt.max() > dirt.min() and truth == dirt.max()  # the truth cell shows the frame with the most dirt


def test_evaluate_fcrno2_gives_the_training_runs_test_metrics(data, tmp_path):

    out = tmp_path / "run"
    trained = train_fcrno2(
        config(
            data=data, out=out, **{"logger.backend": "none", "optim.batch_size": 4, "optim.epochs": 1, "log_images": 0}
        )
    )
    done = run_here(
        "evaluate_fcrno2",
        f"checkpoint={out / 'checkpoint.pt'}",
        f"data={data}",
        "precision=fp32",
        f"out={tmp_path / 'metrics.json'}",
    )
    assert done.returncode == 0, done.stderr[-2000:]
    measured = json.loads((tmp_path / "metrics.json").read_text())["test"]
    for key in ("depth/delta1", "depth/abs_rel", "dirt/f1", "dirt/spot_recall"):
        assert measured[key] == pytest.approx(trained["test"][key], abs=1e-6), key
