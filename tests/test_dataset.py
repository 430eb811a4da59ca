"""The FCRNO2 dataset: a tiny round trip, reproducibility, a killed and resumed collection, bad folders."""

from __future__ import annotations

import json

import pytest
import torch

from cleannav import dataset as ds
from cleannav.dataset import CollectConfig, DatasetError, collect, load_split

TINY = dict(frames=12, width=32, height=24, trajectory_steps=6, every=2, val_fraction=0.25, test_fraction=0.25)


@pytest.fixture
def cfg(tiny_path) -> CollectConfig:
    return CollectConfig(train_world=str(tiny_path), test_world=str(tiny_path), **TINY)


def equal(a, b) -> bool:
    return all(torch.equal(a[k], b[k]) for k in ("rgb", "depth", "dirt", "trajectory"))


def test_tiny_round_trip(cfg, tmp_path):
    root = collect(cfg, tmp_path / "data", progress=False)
    meta = json.loads((root / "meta.json").read_text())
    assert meta["counts"] == {"train": 6, "val": 3, "test": 3} and meta["frames_per_second"] > 0
    train = load_split(root, "train")
    assert train["rgb"].shape == (6, 24, 32, 3) and train["rgb"].dtype == torch.uint8
    assert train["depth"].shape == (6, 1, 24, 32) and train["depth"].dtype == torch.float16
    assert train["dirt"].dtype == torch.uint8 and float(train["depth"].float().max()) > 0
    assert train["rgb"].float().std() > 0
    val_traj = set(load_split(root, "val")["trajectory"].tolist())
    assert not (root.with_name("data.partial")).exists()
    assert val_traj  # trajectories are numbered per split; frames of one trajectory stay in one split
    assert len(set(train["trajectory"].tolist())) == 2  # 3 frames a trajectory


def test_same_seed_same_dataset(cfg, tmp_path):
    a = collect(cfg, tmp_path / "a", progress=False)
    b = collect(cfg, tmp_path / "b", progress=False)
    assert all(equal(load_split(a, s), load_split(b, s)) for s in ds.SPLITS)


def test_killed_collection_resumes_into_the_same_dataset(cfg, tmp_path, monkeypatch):
    calls, real = {"n": 0}, ds._frame

    def dying(td):
        calls["n"] += 1
        if calls["n"] == 5:
            raise KeyboardInterrupt
        return real(td)

    monkeypatch.setattr(ds, "_frame", dying)
    with pytest.raises(KeyboardInterrupt):
        collect(cfg, tmp_path / "data", progress=False)
    assert not (tmp_path / "data").exists()
    progress = json.loads((tmp_path / "data.partial" / "progress.json").read_text())
    assert progress["frames"]["train"] == 3  # the first trajectory finished, the second died
    monkeypatch.setattr(ds, "_frame", real)
    resumed = collect(cfg, tmp_path / "data", progress=False)
    fresh = collect(cfg, tmp_path / "fresh", progress=False)
    assert all(equal(load_split(resumed, s), load_split(fresh, s)) for s in ds.SPLITS)


def test_resume_with_other_settings_refuses(cfg, tmp_path, monkeypatch):
    monkeypatch.setattr(ds, "_frame", lambda td: (_ for _ in ()).throw(KeyboardInterrupt))
    with pytest.raises(KeyboardInterrupt):
        collect(cfg, tmp_path / "data", progress=False)
    other = CollectConfig(**{**cfg.__dict__, "seed": 5})
    with pytest.raises(DatasetError, match=r"progress.json: config.seed is 0 on disk but 5 now"):
        collect(other, tmp_path / "data", progress=False)


def test_finished_dataset_is_never_overwritten(cfg, tmp_path):
    collect(cfg, tmp_path / "data", progress=False)
    with pytest.raises(FileExistsError, match="a finished dataset is already there"):
        collect(cfg, tmp_path / "data", progress=False)


def test_bad_dataset_folders_are_clear(cfg, tmp_path):
    with pytest.raises(DatasetError, match="meta.json: missing"):
        load_split(tmp_path, "train")
    (tmp_path / "meta.json").write_text("{not json")
    with pytest.raises(DatasetError, match="meta.json: unreadable or not JSON"):
        load_split(tmp_path, "train")
    (tmp_path / "meta.json").write_text(json.dumps({"format": "imagenet"}))
    with pytest.raises(DatasetError, match="format is 'imagenet'"):
        load_split(tmp_path, "train")
    root = collect(cfg, tmp_path / "data", progress=False)
    (root / "train" / "meta.json").write_text("garbage")
    with pytest.raises(DatasetError, match="cannot load the memmap split"):
        load_split(root, "train")


def test_bad_collection_settings():
    with pytest.raises(ValueError, match="val_fraction"):
        CollectConfig(val_fraction=1.5)
    with pytest.raises(ValueError, match="frames: need at least 3"):
        CollectConfig(frames=1)
