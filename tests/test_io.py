"""Atomic writes: the usual file mode, stale temps cleaned, a killed writer leaves the old file, a full disk
is named."""

from __future__ import annotations

import errno
import os
import stat

import pytest
import torch

from cleannav.checkpoints import save_checkpoint
from cleannav.files import DiskFullError, atomic_write, atomic_write_bytes


def test_files_get_the_usual_mode(tmp_path):
    old = os.umask(0o022)
    try:
        path = atomic_write_bytes(tmp_path / "a.json", b"{}")
        checkpoint = save_checkpoint(tmp_path / "c.pt", {"kind": "x"})
    finally:
        os.umask(old)
    assert stat.S_IMODE(path.stat().st_mode) == 0o644 and stat.S_IMODE(checkpoint.stat().st_mode) == 0o644


def test_a_killed_writer_leaves_the_old_file_and_the_next_write_cleans_stale_temps(tmp_path):
    path = atomic_write_bytes(tmp_path / "state.json", b"old")

    def killed(tmp):
        tmp.write_bytes(b"half")
        raise KeyboardInterrupt

    with pytest.raises(KeyboardInterrupt):
        atomic_write(path, killed)
    assert path.read_bytes() == b"old" and sorted(p.name for p in tmp_path.iterdir()) == ["state.json"]
    (tmp_path / ".state.json.k3x9.tmp").write_bytes(b"left by a SIGKILL")
    (tmp_path / ".state.json.q7z1.tmp.mp4").write_bytes(b"left by a SIGKILL")
    (tmp_path / ".other.json.a1b2.tmp").write_bytes(b"not ours")
    atomic_write_bytes(path, b"new")
    assert path.read_bytes() == b"new"
    assert sorted(p.name for p in tmp_path.iterdir()) == [".other.json.a1b2.tmp", "state.json"]


def test_a_full_disk_names_the_file_and_keeps_the_old_one(small_disk, tmp_path, monkeypatch):
    folder = small_disk or tmp_path
    path = save_checkpoint(folder / "checkpoint.pt", {"kind": "x", "w": torch.zeros(10)})
    big = {"kind": "x", "w": torch.zeros(200_000)}  # 800 kB: more than the 256 kB disk
    if small_disk is None:  # no tmpfs here: the file system answers ENOSPC on the first write
        monkeypatch.setattr(torch, "save", lambda *a, **k: (_ for _ in ()).throw(OSError(errno.ENOSPC, "full")))
    with pytest.raises(DiskFullError, match=r"checkpoint\.pt: the disk is full \([\d.,]+ MiB free\)"):
        save_checkpoint(path, big)
    assert torch.load(path, weights_only=True)["w"].shape == (10,)
    assert [p.name for p in folder.iterdir()] == ["checkpoint.pt"]


def test_a_wandb_run_resumes_as_the_same_run(tmp_path):
    """A checkpoint's logger state reopens the same offline wandb run (a resumed training logs on to it)."""
    from cleannav.loggers import make_logger

    first = make_logger("wandb", tmp_path, "resume_me", mode="offline")
    first.log_metrics({"train/reward": 1.0}, step=10)
    state = first.state_dict()
    first.close()
    again = make_logger("wandb", tmp_path, "resume_me", mode="offline", state=state, resume_step=10)
    again.log_metrics({"train/reward": 2.0}, step=20)
    assert again.experiment.id == first.experiment.id
    again.close()


def test_a_file_that_cannot_be_written_names_itself_not_a_temp_file(read_only_dir, tmp_path):
    from cleannav.files import WriteError

    for target, why in (
        (read_only_dir / "robot.pt", r"robot\.pt: cannot write into .*read_only"),
        (tmp_path, r"is a folder, not a file to write"),
        (tmp_path / "plain" / "robot.pt", r"plain/robot\.pt: cannot write into .*plain"),
    ):
        if target.parent.name == "plain":
            target.parent.write_text("a file where a folder should be")
        with pytest.raises(WriteError, match=why) as caught:
            atomic_write_bytes(target, b"x")
        assert ".tmp" not in str(caught.value)
    with pytest.raises(WriteError, match=r"/proc/robot\.pt: cannot write"):
        atomic_write_bytes("/proc/robot.pt", b"x")
