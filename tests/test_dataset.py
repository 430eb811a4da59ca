"""The FCRNO2 dataset: a tiny round trip, reproducibility, a killed and resumed collection, bad folders."""

from __future__ import annotations

import json
import os

import pytest
import torch

from cleannav.fcrno2 import dataset as ds
from cleannav.fcrno2.dataset import CollectConfig, DatasetError, collect, load_split
from cleannav.files import DiskFullError

TINY = dict(
    frames=12,
    width=32,
    height=24,
    label_width=32,
    label_height=24,
    trajectory_steps=6,
    every=2,
    val_fraction=0.25,
    test_fraction=0.25,
    random_layouts=0.5,
    procedural_rooms=0.0,
    unseen_rooms=1,
    seed=0,
)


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

    def dying(td, cfg):
        calls["n"] += 1
        if calls["n"] == 5:
            raise KeyboardInterrupt
        return real(td, cfg)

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
    monkeypatch.setattr(ds, "_frame", lambda td, cfg: (_ for _ in ()).throw(KeyboardInterrupt))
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


def test_bad_collection_settings(cfg, tmp_path):
    with pytest.raises(
        ValueError,
        match=r"collect_dataset\.yaml \(with its overrides\): val_fraction must be a number "
        r"in \[0, 0\.45\], got 1\.5",
    ):
        collect(CollectConfig(**{**cfg.__dict__, "val_fraction": 1.5}), tmp_path / "data")
    with pytest.raises(ValueError, match="frames must be an integer >= 3, got 1"):
        collect(CollectConfig(**{**cfg.__dict__, "frames": 1}), tmp_path / "data")
    with pytest.raises(ValueError, match="seed has no value"):
        collect(CollectConfig(**{k: v for k, v in cfg.__dict__.items() if k != "seed"}), tmp_path / "data")
    assert list(tmp_path.glob("data*")) == []


def fresh_equal(cfg, tmp_path, root) -> bool:
    fresh = collect(cfg, tmp_path / "fresh", progress=False)
    return all(equal(load_split(root, s), load_split(fresh, s)) for s in ds.SPLITS)


def test_a_bad_world_is_refused_before_anything_is_written(cfg, tmp_path):
    from envs import WorldError

    with pytest.raises(WorldError, match="nowhere"):
        collect(CollectConfig(**{**cfg.__dict__, "test_world": str(tmp_path / "nowhere.yaml")}), tmp_path / "data")
    assert list(tmp_path.glob("data*")) == []


def test_a_kill_before_the_first_progress_file(cfg, tmp_path):
    (tmp_path / "data.partial").mkdir()
    assert fresh_equal(cfg, tmp_path, collect(cfg, tmp_path / "data", progress=False))


def test_a_kill_while_a_split_is_created(cfg, tmp_path, monkeypatch):
    calls, real = [], os.posix_fallocate

    def dying(fd, offset, length):
        calls.append(fd)
        if len(calls) == 6:  # the second split's memmaps, half made
            raise KeyboardInterrupt
        return real(fd, offset, length)

    monkeypatch.setattr(os, "posix_fallocate", dying)
    with pytest.raises(KeyboardInterrupt):
        collect(cfg, tmp_path / "data", progress=False)
    monkeypatch.undo()
    partial = tmp_path / "data.partial"
    assert (partial / "train" / "meta.json").exists() and not (partial / "val").exists()
    assert fresh_equal(cfg, tmp_path, collect(cfg, tmp_path / "data", progress=False))


def test_a_split_folder_without_its_meta(cfg, tmp_path):
    """As an older collector left it when killed inside the memmap writer."""
    partial = tmp_path / "data.partial"
    (partial / "train").mkdir(parents=True)
    (partial / "train" / "rgb.memmap").write_bytes(b"\0" * 100)
    assert fresh_equal(cfg, tmp_path, collect(cfg, tmp_path / "data", progress=False))


def test_frames_recorded_for_a_split_that_is_gone_say_what_to_delete(cfg, tmp_path, monkeypatch):
    monkeypatch.setattr(ds, "_frame", lambda td, cfg: (_ for _ in ()).throw(KeyboardInterrupt))
    with pytest.raises(KeyboardInterrupt):
        collect(cfg, tmp_path / "data", progress=False)
    monkeypatch.undo()
    partial = tmp_path / "data.partial"
    progress = json.loads((partial / "progress.json").read_text())
    progress["frames"]["train"] = 2
    (partial / "progress.json").write_text(json.dumps(progress))
    import shutil

    shutil.rmtree(partial / "train")
    with pytest.raises(
        DatasetError, match=rf"train/meta.json: missing, but .*records 2 frames of it; delete {partial}"
    ):
        collect(cfg, tmp_path / "data", progress=False)


def test_a_kill_while_the_finished_dataset_is_renamed(cfg, tmp_path, monkeypatch):
    monkeypatch.setattr(ds, "_finish", lambda partial, out: (_ for _ in ()).throw(KeyboardInterrupt))
    with pytest.raises(KeyboardInterrupt):
        collect(cfg, tmp_path / "data", progress=False)
    monkeypatch.undo()
    root = collect(cfg, tmp_path / "data", progress=False)
    assert not (root / "progress.json").exists() and not root.with_name("data.partial").exists()
    assert fresh_equal(cfg, tmp_path, root)


def test_a_full_disk_is_refused_before_collection_with_the_size_needed(cfg, small_disk, tmp_path, monkeypatch):
    folder = small_disk or tmp_path
    big = CollectConfig(
        **{**cfg.__dict__, "frames": 400, "width": 64, "height": 48, "label_width": 64, "label_height": 48}
    )  # 7.4 MB
    if small_disk is None:
        monkeypatch.setattr(ds, "free_bytes", lambda path: 256 * 1024)
    with pytest.raises(DiskFullError, match=r"data: the disk is full \([\d.,]+ MiB free; it needs 7\.0 MiB\)"):
        collect(big, folder / "data", progress=False)
    assert list(folder.iterdir()) == []


def test_space_is_reserved_not_sparse(cfg, small_disk, tmp_path, monkeypatch):
    """Past the free-space check (another writer filled the disk meanwhile), the reservation itself fails
    with the same clear error instead of a SIGBUS later."""
    if small_disk is None:
        pytest.skip("needs a small tmpfs to fill (root)")
    big = CollectConfig(
        **{**cfg.__dict__, "frames": 400, "width": 64, "height": 48, "label_width": 64, "label_height": 48}
    )
    monkeypatch.setattr(ds, "free_bytes", lambda path: 1 << 40)
    with pytest.raises(DiskFullError, match=r"train: the disk is full .* it needs"):
        collect(big, small_disk / "data", progress=False)
    assert [p.name for p in (small_disk / "data.partial").iterdir()] == ["progress.json"]


def test_frames_from_procedural_training_rooms_and_unseen_test_rooms(cfg, tmp_path):
    """procedural_rooms=1: every train and val trajectory in a new procedural training room; test_world=unseen:
    the test trajectories in the unseen suite's rooms, in turn (their seeds recorded in meta.json)."""
    from envs.layouts import TRAINING_ROOM_SEEDS

    rooms = CollectConfig(
        **{**cfg.__dict__, "frames": 24, "procedural_rooms": 1.0, "test_world": "unseen", "unseen_rooms": 2}
    )
    data = collect(rooms, tmp_path / "rooms", progress=False)
    meta = json.loads((data / "meta.json").read_text())
    assert all(seed is not None and seed < TRAINING_ROOM_SEEDS for s in ("train", "val") for seed in meta["rooms"][s])
    assert meta["rooms"]["test"][:2] == [TRAINING_ROOM_SEEDS, TRAINING_ROOM_SEEDS + 1]
    plain = collect(CollectConfig(**{**cfg.__dict__, "frames": 24}), tmp_path / "plain", progress=False)
    assert json.loads((plain / "meta.json").read_text())["rooms"]["train"][0] is None
    for split in ("train", "test"):  # other rooms, other pictures
        assert not torch.equal(load_split(data, split)["rgb"], load_split(plain, split)["rgb"])
