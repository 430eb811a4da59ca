"""FCRNO2 training (paper Sections IV-A, IV-C): batches, per-task losses, evaluation, pictures, the
training loop, and loading a trained FCRNO2 by path."""

from __future__ import annotations

import json
import math
import time
from pathlib import Path
from typing import Callable, Iterator

import cv2
import numpy as np
import torch
from omegaconf import DictConfig, OmegaConf
from tensordict import TensorDict
from tqdm import tqdm, trange

from cleannav.checkpoints import CheckpointError, check_same_config, load_checkpoint, refuse_overwrite, save_checkpoint
from cleannav.configs import check_config
from cleannav.device import pick_device, set_threads
from cleannav.fcrno2.config import SOURCE
from cleannav.fcrno2.dataset import load_split
from cleannav.fcrno2.losses import berhu, dirt_loss
from cleannav.fcrno2.metrics import DepthMetrics, DirtMetrics
from cleannav.fcrno2.network import CHECKPOINT_KIND, forward_at, model_config_dict
from cleannav.files import atomic_write_bytes
from cleannav.loggers import log_image, make_logger
from cleannav.report.images import colour_depth, gray
from modules.fcrn import FCRNO2, make_fcrn

MAY_CHANGE = (
    "optim.epochs",
    "time_limit_min",
    "log_images",
    "logger",
    "device",
    "resume",
    "out",
    "data",
    "data_in_ram",
    "threads",
)
"""Settings a resume may set anew (a longer run, the dataset moved); the others must be the run's own."""


def batches(data: TensorDict, batch_size: int, generator: torch.Generator | None = None) -> Iterator[TensorDict]:
    """Mini-batches of a (memory-mapped) split; shuffled when a generator is given."""
    n = data.batch_size[0]
    order = torch.randperm(n, generator=generator) if generator is not None else torch.arange(n)
    for start in range(0, n, batch_size):
        index = order[start : start + batch_size].sort().values
        yield data[index]


def prepare(
    batch: TensorDict,
    device: torch.device,
    dirt_threshold: float,
    hflip: bool = False,
    generator: torch.Generator | None = None,
) -> tuple[torch.Tensor, torch.Tensor, torch.Tensor]:
    """RGB (N, 3, H, W) in 0..1, depth (N, 1, H, W) metres, dirt mask (N, 1, H, W) in {0, 1}."""
    rgb = batch["rgb"].permute(0, 3, 1, 2).float().div_(255)
    depth = batch["depth"].float()
    dirt = (batch["dirt"].float() / 255 > dirt_threshold).float()
    if hflip:
        flip = torch.rand(rgb.shape[0], generator=generator) < 0.5
        rgb[flip], depth[flip], dirt[flip] = rgb[flip].flip(-1), depth[flip].flip(-1), dirt[flip].flip(-1)
    memory = torch.channels_last if device.type == "cpu" else torch.contiguous_format
    return rgb.to(device, memory_format=memory), depth.to(device), dirt.to(device)


def task_losses(
    raw: dict[str, torch.Tensor], depth: torch.Tensor, dirt: torch.Tensor, dirt_fn: Callable
) -> dict[str, torch.Tensor]:
    """berHu on valid depth pixels; the configured loss on the dirt mask."""
    losses = {}
    if "depth" in raw:
        losses["depth"] = berhu(raw["depth"], depth, depth > 0)
    if "dirt" in raw:
        losses["dirt"] = dirt_fn(raw["dirt"], dirt)
    return losses


@torch.no_grad()
def evaluate(
    model: FCRNO2,
    data: TensorDict,
    device: torch.device,
    dirt_fn: Callable,
    dirt_threshold: float,
    batch_size: int = 32,
    precision: str = "fp32",
) -> dict[str, float]:
    """Mean losses and metrics of a split (depth: `depth/...`, dirt: `dirt/...`), the forward at `precision`
    (`forward_at`: fp32, or bf16 autocast as perception runs it)."""
    model.eval()
    depth_m, dirt_m = DepthMetrics(), DirtMetrics()
    totals: dict[str, float] = {}
    n = 0
    for batch in batches(data, batch_size):
        rgb, depth, dirt = prepare(batch, device, dirt_threshold)
        raw = forward_at(model, rgb, precision)
        for task, loss in task_losses(raw, depth, dirt, dirt_fn).items():
            totals[task] = totals.get(task, 0.0) + float(loss) * len(batch)
        out = model.activate(raw)
        if "depth" in out:
            depth_m.update(out["depth"].cpu(), depth.cpu())
        if "dirt" in out:
            dirt_m.update(out["dirt"].cpu() > 0.5, dirt.cpu() > 0.5)
        n += len(batch)
    result = {f"{task}/loss": total / max(n, 1) for task, total in totals.items()}
    if "depth" in model.config.tasks:
        result.update({f"depth/{k}": v for k, v in depth_m.summary().items()})
    if "dirt" in model.config.tasks:
        result.update({f"dirt/{k}": v for k, v in dirt_m.summary().items()})
    return result


def _rgb_cell(rgb: torch.Tensor, shape: tuple[int, int]) -> np.ndarray:
    """One (3, H, W) image in 0..1 as an RGB uint8 cell of the truth's (h, w)."""
    image = (rgb.permute(1, 2, 0).cpu().numpy() * 255).astype(np.uint8)
    return cv2.resize(image, shape[::-1], interpolation=cv2.INTER_AREA)


@torch.no_grad()
def sample_grid(
    model: FCRNO2, data: TensorDict, device: torch.device, dirt_threshold: float, count: int = 4
) -> np.ndarray:
    """Rows of RGB | depth truth | depth prediction | dirt truth | dirt prediction (RGB uint8)."""
    model.eval()
    batch = data[torch.linspace(0, data.batch_size[0] - 1, count).long()]
    rgb, depth, dirt = prepare(batch, device, dirt_threshold)
    out = model.predict(rgb)
    blank = np.zeros((*depth.shape[-2:], 3), np.uint8)
    rows = []
    for i in range(count):
        cells = [_rgb_cell(rgb[i], depth.shape[-2:]), colour_depth(depth[i, 0].cpu().numpy())]
        cells.append(colour_depth(out["depth"][i, 0].cpu().numpy()) if "depth" in out else blank)
        cells.append(gray(dirt[i, 0].cpu().numpy()))
        cells.append(gray(out["dirt"][i, 0].cpu().numpy()) if "dirt" in out else blank)
        rows.append(np.concatenate(cells, axis=1))
    return np.concatenate(rows, axis=0)


def variant_samples(models: dict[str, FCRNO2], data: TensorDict, dirt_threshold: float, count: int = 3) -> np.ndarray:
    """The paper's Figure 8 for every variant: per frame a dirt row above a depth row, columns RGB | truth | each
    variant's prediction (blank where a single-task variant has no such output), each column named on top. The
    frames: of every 50th of the split, the `count` with the most dirt in view (in split order), so the dirt
    columns have something to show."""
    candidates = torch.arange(0, data.batch_size[0], max(1, data.batch_size[0] // 50))
    rgb, depth, dirt = prepare(data[candidates], torch.device("cpu"), dirt_threshold)
    picked = dirt.sum((1, 2, 3)).topk(min(count, len(candidates))).indices.sort().values
    rgb, depth, dirt = rgb[picked], depth[picked], dirt[picked]
    outputs = {name: model.cpu().eval().predict(rgb) for name, model in models.items()}
    h, w = depth.shape[-2:]
    blank = np.full((h, w, 3), 255, np.uint8)
    header = np.full((28, w * (2 + len(models)), 3), 255, np.uint8)
    for k, name in enumerate(["RGB", "truth", *models]):
        cv2.putText(header, name, (k * w + 6, 20), cv2.FONT_HERSHEY_SIMPLEX, 0.55, (0, 0, 0), 1, cv2.LINE_AA)
    rows = [header]
    for i in range(len(picked)):
        image = _rgb_cell(rgb[i], (h, w))
        for task, truth, colour in (("dirt", dirt, gray), ("depth", depth, colour_depth)):
            cells = [image if task == "dirt" else blank, colour(truth[i, 0].numpy())]
            cells += [colour(out[task][i, 0].numpy()) if task in out else blank for out in outputs.values()]
            rows.append(np.concatenate(cells, axis=1))
        rows.append(np.full((8, header.shape[1], 3), 255, np.uint8))  # a gap between frames
    return np.concatenate(rows[:-1], axis=0)


def _mean(values: list[float]) -> float:
    return sum(values) / max(len(values), 1)


def train_fcrno2(cfg: DictConfig) -> dict[str, dict[str, float]]:
    """Train FCRNO2 by `cfg` (recipes/config/train_fcrno2.yaml); returns the val and test metrics.

    The network's output size is the dataset's image size; its input size is the preset's.
    Adam at the paper's 5e-5, batch 16, horizontal flips; one atomic checkpoint per epoch, which
    `resume=true` continues (model, optimizer, epoch, RNG, logger run). An existing checkpoint is
    never overwritten by a fresh run.
    """
    check_config(cfg, SOURCE)
    out, dirt_fn = Path(cfg.out), dirt_loss(**cfg.dirt_loss)
    path = out / "checkpoint.pt"
    device = pick_device(cfg.device)
    set_threads(cfg.threads)
    torch.manual_seed(cfg.seed)
    train, val = load_split(cfg.data, "train"), load_split(cfg.data, "val")
    if cfg.data_in_ram:
        train = train.to_tensordict()  # the memmap's dtypes (uint8 RGB) in RAM: batches gather without page faults
    sizes = {"input_size": tuple(cfg.fcrn.input_size)} if cfg.fcrn.input_size else {}
    model = make_fcrn(
        cfg.fcrn.preset,
        L=cfg.fcrn.L,
        tasks=list(cfg.fcrn.tasks),
        **sizes,
        output_size=tuple(train["depth"].shape[-2:]),
        dirt_activation="identity" if cfg.dirt_loss.name == "berhu" else "sigmoid",
    ).to(device)
    if device.type == "cpu":
        model = model.to(memory_format=torch.channels_last)
    weights = {"depth": cfg.loss.depth_weight, "dirt": cfg.loss.dirt_weight}
    optimizer = torch.optim.Adam(model.parameters(), lr=cfg.optim.lr)
    epoch, step, history, logger_state = 0, 0, [], None
    refuse_overwrite(path, cfg.resume)
    if cfg.resume:
        state = load_checkpoint(
            path, CHECKPOINT_KIND, ("config", "model_config", "model", "optimizer", "epoch", "step", "history", "rng")
        )
        check_same_config(path, state["config"], OmegaConf.to_container(cfg, resolve=True), MAY_CHANGE)
        if state["model_config"] != model_config_dict(model):
            raise CheckpointError(
                f"{path}: field 'model_config' {state['model_config']} differs from the "
                f"config asked for now {model_config_dict(model)}"
            )
        model.load_state_dict(state["model"])
        optimizer.load_state_dict(state["optimizer"])
        epoch, step, history = state["epoch"], state["step"], list(state["history"])
        logger_state, _ = state.get("logger"), torch.set_rng_state(state["rng"])
    logger = make_logger(
        cfg.logger.backend,
        out,
        cfg.logger.name,
        cfg.logger.project,
        cfg.logger.mode,
        state=logger_state,
        config=OmegaConf.to_container(cfg, resolve=True),
        resume_step=step if cfg.resume else None,
    )
    began, generator = time.perf_counter(), torch.Generator()
    for epoch in trange(epoch, cfg.optim.epochs, desc="epochs", initial=epoch, total=cfg.optim.epochs):
        model.train()
        generator.manual_seed(cfg.seed * 100_003 + epoch)
        running: dict[str, list[float]] = {}
        bar = tqdm(
            batches(train, cfg.optim.batch_size, generator),
            leave=False,
            desc=f"epoch {epoch + 1}",
            total=math.ceil(len(train) / cfg.optim.batch_size),
        )
        for batch in bar:
            rgb, depth, dirt = prepare(batch, device, cfg.loss.dirt_threshold, cfg.augment.hflip, generator)
            losses = task_losses(forward_at(model, rgb, cfg.optim.precision), depth, dirt, dirt_fn)
            loss = sum(weights[task] * value for task, value in losses.items())
            optimizer.zero_grad(set_to_none=True)
            loss.backward()
            optimizer.step()
            step += 1
            for task, value in losses.items():
                running.setdefault(task, []).append(float(value.detach()))
            bar.set_postfix({task: f"{values[-1]:.4f}" for task, values in running.items()})
        record = {
            "epoch": epoch + 1,
            "step": step,
            **{f"train/{t}/loss": _mean(v) for t, v in running.items()},
            **{f"val/{k}": v for k, v in evaluate(model, val, device, dirt_fn, cfg.loss.dirt_threshold).items()},
        }
        history.append(record)
        if logger is not None:
            logger.log_metrics({k: v for k, v in record.items() if k != "step"}, step=step)
            log_image(
                logger,
                out,
                "val/samples",
                sample_grid(model, val, device, cfg.loss.dirt_threshold, cfg.log_images),
                step,
            )
        save_checkpoint(
            path,
            {
                "kind": CHECKPOINT_KIND,
                "config": OmegaConf.to_container(cfg, resolve=True),
                "model_config": model_config_dict(model),
                "model": model.state_dict(),
                "optimizer": optimizer.state_dict(),
                "epoch": epoch + 1,
                "step": step,
                "history": history,
                "rng": torch.get_rng_state(),
                "logger": logger.state_dict() if logger is not None else None,
            },
        )
        if cfg.time_limit_min and time.perf_counter() - began > 60 * cfg.time_limit_min:
            break
    result = {
        "val": evaluate(model, val, device, dirt_fn, cfg.loss.dirt_threshold),
        "test": evaluate(model, load_split(cfg.data, "test"), device, dirt_fn, cfg.loss.dirt_threshold),
        "epochs": epoch + 1,
        "train_minutes": (time.perf_counter() - began) / 60,
    }
    atomic_write_bytes(out / "metrics.json", json.dumps(result, indent=2).encode())
    if logger is not None:
        logger.log_metrics({f"test/{k}": v for k, v in result["test"].items()}, step=step)
        logger.close()
    return result
