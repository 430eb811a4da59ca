"""Shared fixtures: tiny worlds and small images keep the suite fast."""

from __future__ import annotations

import copy
import os
import shutil
from pathlib import Path

import pytest
import yaml
from filelock import FileLock

from cleannav.processes import worker_context

TINY = {
    "name": "tiny",
    "size": 4.0,
    "tile": 0.5,
    "start": {"x": 0.0, "y": 0.0, "yaw": 0.0},
    "obstacles": [
        {"shape": "box", "x": 1.0, "y": 1.0, "size": [0.6, 0.4], "yaw": 0.2},
        {"shape": "cylinder", "x": -1.0, "y": 1.0, "radius": 0.3},
        {"shape": "prism", "x": -1.0, "y": -1.0, "side": 0.6},
    ],
    "dirt": [[1.25, -0.75], [-1.75, 0.25]],
}

FORKSERVER = worker_context("envs").get_start_method()
"""The start method of the env workers that tests build themselves, as the project starts its own."""
TINY_IMAGE = (64, 80)
"""(H, W) of the trained fixture's camera and FCRNO2."""
TINY_CAMERA = (f"image.height={TINY_IMAGE[0]}", f"image.width={TINY_IMAGE[1]}")
"""The overrides of a run whose Q-network takes the trained fixture's weights."""


def oracle_run(world, max_steps: int) -> dict:
    """The oracle's first run in `world` as an evaluation with the suite's stuck rule runs it (seed 0, the `stop`
    contact), without the figures and files an evaluation writes: what the tests of a suite's rooms check."""
    from cleannav.evaluation.protocol import Job, Runner, StuckRule

    runner = Runner()
    try:
        return runner(Job("oracle", world, max_steps, (0,), StuckRule()))[0]
    finally:
        runner.close()


@pytest.fixture
def tiny_raw() -> dict:
    """A fresh copy of the tiny world's mapping, to edit in a test."""
    return copy.deepcopy(TINY)


@pytest.fixture
def write_world(tmp_path: Path):
    """Write a mapping (or raw text) as a world file and return its path."""

    def write(content, name: str = "world.yaml") -> Path:
        path = tmp_path / name
        path.write_text(content if isinstance(content, str) else yaml.safe_dump(content))
        return path

    return write


@pytest.fixture
def tiny_path(write_world, tiny_raw) -> Path:
    return write_world(tiny_raw, "tiny.yaml")


@pytest.fixture
def small_disk(tmp_path: Path):
    """A 256 KiB tmpfs to fill, where this process may mount one (root); else None, and the test simulates
    ENOSPC instead."""
    import subprocess

    folder = tmp_path / "small_disk"
    folder.mkdir()
    mounted = (
        subprocess.run(
            ["mount", "-t", "tmpfs", "-o", "size=256k", "tmpfs", str(folder)], capture_output=True
        ).returncode
        == 0
    )
    yield folder if mounted else None
    if mounted:
        subprocess.run(["umount", str(folder)], check=True)


@pytest.fixture
def read_only_dir(tmp_path: Path):
    """A folder nothing can be written into: a read-only tmpfs for root (whom modes do not stop), else mode 0555."""
    import os
    import subprocess

    folder = tmp_path / "read_only"
    folder.mkdir()
    if os.geteuid() != 0:
        folder.chmod(0o555)
        yield folder
        folder.chmod(0o755)
        return
    if (
        subprocess.run(
            ["mount", "-t", "tmpfs", "-o", "ro,size=64k", "tmpfs", str(folder)], capture_output=True
        ).returncode
        != 0
    ):
        pytest.skip("root without the right to mount a read-only tmpfs: no read-only folder to test with")
    yield folder
    subprocess.run(["umount", str(folder)], check=True)


@pytest.fixture(scope="session")
def trained_run(tmp_path_factory) -> Path:
    """A 2-episode FCRNO2-perception run on the tiny world, its camera 80 x 64 and its FCRNO2 random (an eighth of
    the cpu preset's width at the camera's size, written beside it): every evaluation path at a fraction of the
    shipped robot's arithmetic. Trained once a session: pytest-xdist's workers share it, the first to ask training
    it under a file lock (pytest-xdist's way for a session fixture); the tests only read it."""
    if "PYTEST_XDIST_WORKER" not in os.environ:  # one process: its own session folder
        return _train_tiny(tmp_path_factory.mktemp("run"))
    root = tmp_path_factory.getbasetemp().parent / "trained_run"
    with FileLock(f"{root}.lock"):
        if not (root / "trained").is_file():
            shutil.rmtree(root, ignore_errors=True)  # a worker's attempt that failed part way
            root.mkdir()
            (_train_tiny(root) / "trained").touch()
    return root


def _train_tiny(root: Path) -> Path:
    from hydra import compose, initialize_config_dir

    from cleannav.checkpoints import save_checkpoint
    from cleannav.d3qn.training import train_d3qn
    from cleannav.fcrno2.network import model_config_dict
    from modules.fcrn import make_fcrn

    (root / "tiny.yaml").write_text(yaml.safe_dump(TINY))
    model = make_fcrn("cpu", L=2, width=0.125, input_size=TINY_IMAGE, output_size=TINY_IMAGE)
    fcrno2 = save_checkpoint(
        root / "fcrno2" / "checkpoint.pt",
        {"kind": "fcrno2", "model": model.state_dict(), "model_config": model_config_dict(model)},
    )
    with initialize_config_dir(
        config_dir=str(Path(__file__).resolve().parents[1] / "recipes" / "config"), version_base=None
    ):
        cfg = compose(
            "train_d3qn",
            overrides=[
                f"perception.checkpoint={fcrno2}",
                f"world={root / 'tiny.yaml'}",
                f"out={root / 'd3qn'}",
                "logger.backend=none",
                "replay.storage=memory",
                "episodes=2",
                "random_episodes=1",
                "eval.every=0",
                "checkpoint.every=1",
                "max_episode_steps=20",
                *TINY_CAMERA,
            ],
        )
    train_d3qn(cfg)
    return root


def model_of(cfg, env):
    """The config's Q-network for `env` as `train_d3qn` builds it (no FCRNO2: images at the camera's size)."""
    from cleannav.d3qn.factories import make_model, model_image_size

    return make_model(env, cfg.model.views, cfg.model.head, model_image_size(cfg, None))


def exploration_of(cfg, actor, env):
    """The config's exploration over `actor`, as `train_d3qn` builds it."""
    from cleannav.d3qn.factories import make_exploration

    e = cfg.exploration
    return make_exploration(actor, env, e.eps_init, e.eps_end, e.annealing_steps, cfg.get("reflex", "none"), cfg.seed)
