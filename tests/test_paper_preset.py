"""The paper's FCRNO2 preset (ResNet-50; RGB in at its own size, depth and dirt out at the label size)
through every stage, at tiny sizes: dataset, FCRNO2 training, perception, D3QNI2 training, evaluation."""

from __future__ import annotations

from pathlib import Path

import torch
from hydra import compose, initialize_config_dir

from cleannav.d3qn.training import train_d3qn
from cleannav.evaluation.protocol import Protocol, evaluate
from cleannav.fcrno2.dataset import CollectConfig, collect, load_split
from cleannav.fcrno2.network import load_fcrno2
from cleannav.fcrno2.training import train_fcrno2
from envs import load_world

CONFIG = str(Path(__file__).resolve().parents[1] / "recipes" / "config")


def config(name: str, *overrides: str):
    with initialize_config_dir(config_dir=CONFIG, version_base=None):
        return compose(name, overrides=list(overrides))


def test_paper_preset_end_to_end_at_tiny_sizes(tiny_path, tmp_path):
    data = collect(
        CollectConfig(
            frames=12,
            width=76,
            height=57,
            label_width=40,
            label_height=32,
            train_world=str(tiny_path),
            test_world=str(tiny_path),
            val_fraction=0.25,
            test_fraction=0.25,
            trajectory_steps=6,
            every=2,
            random_layouts=0.5,
            procedural_rooms=0.0,
            unseen_rooms=1,
            seed=0,
        ),
        tmp_path / "data",
        progress=False,
    )
    train = load_split(data, "train")
    assert train["rgb"].shape[1:] == (57, 76, 3) and train["depth"].shape[1:] == (1, 32, 40)

    train_fcrno2(
        config(
            "train_fcrno2",
            "fcrn=paper",
            "fcrn.input_size=[57,76]",
            f"data={data}",
            f"out={tmp_path / 'fcrno2'}",
            "optim.epochs=1",
            "optim.batch_size=4",
            "logger.backend=none",
        )
    )
    fcrno2 = load_fcrno2(tmp_path / "fcrno2" / "checkpoint.pt")
    assert fcrno2.config.encoder == "resnet50" and fcrno2.config.output_size == (32, 40)

    d3qn = tmp_path / "d3qn"
    result = train_d3qn(
        config(
            "train_d3qn",
            f"perception.checkpoint={tmp_path / 'fcrno2' / 'checkpoint.pt'}",
            "image.width=76",
            "image.height=57",
            f"world={tiny_path}",
            f"out={d3qn}",
            "logger.backend=none",
            "replay.storage=memory",
            "episodes=2",
            "random_episodes=1",
            "eval.every=2",
            "max_episode_steps=8",
            "optim.batch_size=4",
        )
    )
    assert result["episodes"] == 2 and result["history"][-1]["updates"] > 0
    actor = torch.load(d3qn / "checkpoint.pt", weights_only=True)["actor"]
    first_convs = [v.shape for k, v in actor.items() if k.endswith("net.0.weight")]
    assert first_convs == [torch.Size([32, 4, 10, 14])] * 2
    # depth (4, 32, 40) and the dirt crop's bottom 19 rows (4, 19, 40) both give 2 x 3 x 64 features
    assert next(v for k, v in actor.items() if k.endswith("head.value.0.weight")).shape[1] == 2 * 384
    runs = evaluate(load_world(tiny_path), [str(d3qn / "checkpoint.pt")], tmp_path / "eval", Protocol(1, 5))
    assert runs["d3qn"]["runs"][0]["steps"] <= 5
