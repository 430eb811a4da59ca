"""Experiment loggers: torchrl's WandbLogger (offline by default) or CSVLogger, plus pictures."""

from __future__ import annotations

from pathlib import Path
from typing import Any, Mapping

import numpy as np
from torchrl.record.loggers import CSVLogger, Logger, WandbLogger

from cleannav.configs import BACKENDS
from cleannav.files import atomic_write_bytes, save_png


def make_logger(
    backend: str,
    out: str | Path,
    name: str,
    project: str = "cleannav",
    mode: str = "offline",
    state: Mapping[str, Any] | None = None,
    config: dict | None = None,
    resume_step: int | None = None,
) -> Logger | None:
    """A logger writing under `out`; `state` (from `logger.state_dict()`) resumes the same run.

    On a resume from the checkpoint taken at `resume_step`, CSV rows logged after it (by the run that
    was killed) are dropped, so the resumed run does not log those steps twice.
    """
    if backend not in BACKENDS:
        raise ValueError(f"logger.backend: unknown backend {backend!r} (known: {', '.join(BACKENDS)})")
    if mode not in ("offline", "online"):
        raise ValueError(f"logger.mode: expected 'offline' or 'online', got {mode!r}")
    out = Path(out)
    if backend == "none":
        return None
    if backend == "csv":
        if resume_step is not None:
            prune_csv_log(out / "csv", resume_step)
        logger: Logger = CSVLogger(name, log_dir=str(out / "csv"))
    else:
        # torchrl 0.15 keeps the run's id under "local" (earlier releases at the top level)
        run_id = (state.get("local") or state).get("id") if state else None
        logger = WandbLogger(
            name,
            offline=mode == "offline",
            save_dir=str(out),
            project=project,
            id=run_id,
            log_env_packages=False,
            config=config or {},
        )
    if state:
        logger.load_state_dict(state)
    return logger


def prune_csv_log(folder: Path, last_step: int) -> None:
    """Drop the rows after `last_step` from every scalar file of torchrl's CSVLogger (`step,value` lines)."""
    for path in folder.rglob("scalars/**/*.csv"):
        lines = path.read_text().splitlines(keepends=True)
        kept = [line for line in lines if line.strip() and int(float(line.split(",", 1)[0])) <= last_step]
        if len(kept) < len(lines):
            atomic_write_bytes(path, "".join(kept).encode())


def log_image(logger: Logger | None, out: str | Path, name: str, image: np.ndarray, step: int) -> Path:
    """Save an RGB uint8 image as `out/images/<name>_<step>.png`, and send it to wandb when in use."""
    path = save_png(Path(out) / "images" / f"{name.replace('/', '_')}_{step:06d}.png", image)
    if isinstance(logger, WandbLogger):
        import wandb

        logger.log_metrics({name: wandb.Image(image)}, step=step)
    return path


def log_video_file(logger: Logger | None, name: str, path: str | Path, step: int) -> None:
    """Send an MP4 already written at `path` to wandb when in use (other backends keep the file only)."""
    if isinstance(logger, WandbLogger):
        import wandb

        logger.log_metrics({name: wandb.Video(str(path), format="mp4")}, step=step)
