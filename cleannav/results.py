"""The committed `results/`: the paper's experiments as measured tables and pictures, written from the runs' own
outputs (training checkpoints or policy files, evaluations' results.json, the FCRNO2 ablation's folder), never
typed by hand, so that `python recipes/report_results.py` regenerates every file.

- Table I: each configuration's setting (layout, k_a, views, perception) and training runs (one a seed):
  episodes, frames, updates, minutes and the mean reward of the first and last 50 episodes, with the mean and the
  spread (min to max) over seeds;
- Fig. 10: the configurations' reward curves (moving mean of 50 episodes; the mean over seeds, a +- std band), in
  the pictures the config names;
- Table II: the evaluations' rows side by side, and the paper's numbers beside ours;
- the FCRNO2 ablation (Section IV-C): the test metrics of every variant and its validation loss curves (Figs. 8-9).
"""

from __future__ import annotations

import json
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Optional

import numpy as np
from omegaconf import MISSING

from cleannav.checkpoints import CheckpointError, load_checkpoint
from cleannav.configs import COUNT, ranged, register
from cleannav.d3qn.policy_file import load_robot
from cleannav.fcrno2.network import CHECKPOINT_KIND as FCRNO2_KIND
from cleannav.files import atomic_write_bytes, save_png
from cleannav.report.charts import line_chart, seeds_chart
from cleannav.report.tables import PAPER_TABLE_II, ablation_table, paper_table, table

SOURCE = "recipes/config/report_results.yaml (with its overrides)"


@dataclass
class Captions:
    """What each table's runs were: where their settings differ from the paper's, and the protocol."""

    table1: str = MISSING
    table2: str = MISSING
    ablation: str = MISSING


@dataclass
class ReportResultsConfig:
    """`recipes/config/report_results.yaml`: where the runs are (`root`, for the paths below) and where to
    write; Table I's configurations, each a list of training runs (run folders, checkpoints or policy files; one
    a seed); Table II's evaluation folders, and the paper's row beside a row of another name (`paper_rows`); the
    FCRNO2 ablation's folder; the reward curves' pictures (`figures`, by file stem; none named: one Fig. 10 of
    every configuration) and window; the tables' captions."""

    root: str = MISSING
    out: str = MISSING
    training: dict[str, list[str]] = MISSING
    evaluations: list[str] = MISSING
    ablation: Optional[str] = None
    paper_rows: dict[str, str] = field(default_factory=dict)
    figures: dict[str, Any] = field(default_factory=dict)   # {title, configurations}, checked by pick_figures
    window: int = ranged(**COUNT)
    captions: Captions = MISSING


register(ReportResultsConfig, "report_results_schema")


def _path(value: str) -> Path:
    return Path(value).expanduser()


def read_training(groups: dict[str, list[str]]) -> dict[str, list[dict]]:
    """Each configuration's runs as (source, training summary, per-episode rewards); a run that does not load
    is a clear error naming the configuration and the file."""
    out = {}
    for name, runs in groups.items():
        if not runs:
            raise ValueError(f"training.{name}: expected at least one run")
        out[name] = []
        for run in runs:
            source = _path(run) / "checkpoint.pt" if _path(run).is_dir() else _path(run)
            try:
                robot = load_robot(source, with_fcrno2=False)
            except CheckpointError as err:
                raise ValueError(f"training.{name}: {err}") from err
            out[name].append({"source": str(run), "setting": setting(robot.config), **robot.training})
    return out


def setting(config: dict) -> dict:
    """Table I's columns of what a run learned in (the paper's layout and k_a, the Q-network's views) and from
    what perception."""
    return {"layout": config["layout"]["kind"], "k_a": config["reward"].get("k_a", "-"),
            "views": "+".join(config["model"]["views"]), "perception": config["perception"]["name"]}


def _spread(values: list[float]) -> dict:
    return {"mean": float(np.mean(values)), "min": float(np.min(values)), "max": float(np.max(values))}


def table1(runs: dict[str, list[dict]]) -> dict[str, dict]:
    """Per configuration: its first run's setting, every run's summary, and the mean and spread of its figures
    over the runs."""
    keys = ("episodes", "frames", "updates", "minutes", "reward_first_50", "reward_last_50")
    return {name: {"runs": [{"source": r["source"], **r["summary"]} for r in group], **group[0].get("setting", {}),
                   **{k: _spread([r["summary"][k] for r in group]) for k in keys}}
            for name, group in runs.items()}


def table1_markdown(rows: dict[str, dict], caption: str) -> str:
    """Table I's training figures as Markdown: a value, or the mean with the min-max over seeds."""
    def cell(s: dict, fmt: str) -> str:
        mean = format(s["mean"], fmt)
        return mean if s["min"] == s["max"] else f"{mean} ({format(s['min'], fmt)} to {format(s['max'], fmt)})"
    lines = [caption, "", "| configuration | layout | k_a | views | perception | seeds | episodes | frames | updates | "
             "training minutes | mean reward, episodes 1-50 | mean reward, last 50 episodes |", "|---" * 12 + "|"]
    for name, r in rows.items():
        lines.append(f"| {name} | {r.get('layout', '-')} | {r.get('k_a', '-')} | {r.get('views', '-')} | "
                     f"{r.get('perception', '-')} | {len(r['runs'])} | {cell(r['episodes'], ',.0f')} | "
                     f"{cell(r['frames'], ',.0f')} | {cell(r['updates'], ',.0f')} | {cell(r['minutes'], '.1f')} | "
                     f"{cell(r['reward_first_50'], '+.2f')} | {cell(r['reward_last_50'], '+.2f')} |")
    return "\n".join(lines) + "\n"


def reward_figure(runs: dict[str, list[dict]], window: int, title: str) -> np.ndarray:
    """The reward curves of these configurations (`seeds_chart`: the mean over seeds, a +- std band)."""
    return seeds_chart({name: [r["rewards"] for r in group] for name, group in runs.items()}, window,
                       f"training reward, {title}: mean of {window} episodes over seeds (band: +- std)")


def pick_figures(figures: dict[str, dict] | None, configurations: list[str]) -> dict[str, dict]:
    """Each picture's title and configurations (one `fig10_rewards` of all when none are named); a configuration
    that Table I does not have is an error naming the picture."""
    if not figures:
        return {"fig10_rewards": {"title": "paper Fig. 10", "configurations": configurations}}
    for stem, figure in figures.items():
        if not isinstance(figure, dict) or set(figure) != {"title", "configurations"}:
            raise ValueError(f"figures.{stem}: expected {{title, configurations}}, got {figure!r}")
        unknown = [c for c in figure["configurations"] if c not in configurations]
        if unknown or not figure["configurations"]:
            raise ValueError(f"figures.{stem}.configurations: {unknown or 'empty'} not among training's "
                             f"{', '.join(configurations)}")
    return figures


def read_evaluations(folders: list[str]) -> dict[str, dict]:
    """The rows of every evaluation's results.json, in order, a row run with another contact model than `stop`
    named with it (`x contact=slide`: the same robot under both models is two rows); a row name twice is an error
    naming both files."""
    rows, origin = {}, {}
    for k, folder in enumerate(folders):
        path = _path(folder) / "results.json"
        try:
            results = json.loads(path.read_text())
        except (OSError, ValueError) as err:
            raise ValueError(f"evaluations[{k}]: {path}: not a readable results.json ({err})") from err
        for name, row in results.items():
            contact = row.get("contact", "stop")
            name = name if contact == "stop" else f"{name} contact={contact}"
            if name in rows:
                raise ValueError(f"evaluations[{k}]: {path}: row {name!r} is already in {origin[name]}")
            rows[name], origin[name] = row, path
    return rows


def read_ablation(folder: str) -> tuple[dict, dict[str, dict]]:
    """The ablation's test metrics (its results.json) and each variant's validation loss curves (`loss_curves`)."""
    path = _path(folder)
    try:
        results = json.loads((path / "results.json").read_text())
    except (OSError, ValueError) as err:
        raise ValueError(f"ablation: {path / 'results.json'}: not a readable ablation result ({err})") from err
    try:
        return results, loss_curves(path, list(results))
    except CheckpointError as err:
        raise ValueError(f"ablation: {err}") from err


def loss_curves(folder: Path, variants: list[str]) -> dict[str, dict]:
    """Each variant's validation loss by task (depth, dirt) over training images seen, from the history in
    `folder/<variant>/checkpoint.pt`; a single-task variant has a curve for its task only."""
    curves = {"depth": {}, "dirt": {}}
    for name in variants:
        state = load_checkpoint(folder / name / "checkpoint.pt", FCRNO2_KIND, ("history", "config.optim.batch_size"))
        batch, history = state["config"]["optim"]["batch_size"], state["history"]
        for task in curves:
            if history and f"val/{task}/loss" in history[0]:
                curves[task][name] = ([h["step"] * batch for h in history], [h[f"val/{task}/loss"] for h in history])
    return curves


def loss_chart(series: dict, task: str) -> np.ndarray:
    """One task's validation loss curves of every variant (paper Figs. 8-9)."""
    return line_chart(series, f"FCRNO2 validation {task} loss (paper Figs. 8-9)", "training images seen", "loss")


def write_results(out: Path, training: dict[str, list[str]], evaluations: list[str], ablation: str | None,
                  window: int, captions: dict[str, str], paper_rows: dict[str, str] | None = None,
                  figures: dict[str, dict] | None = None) -> list[Path]:
    """Read every input first (a bad one fails before anything is written), then write the files; returns them."""
    figures = pick_figures(figures, list(training)) if training else {}
    runs = read_training(training) if training else None
    evaluated = read_evaluations(evaluations) if evaluations else None
    ablated = read_ablation(ablation) if ablation else None
    for ours, paper in (paper_rows or {}).items():
        if ours not in (evaluated or {}) or paper not in PAPER_TABLE_II:
            raise ValueError(f"paper_rows.{ours}: {ours!r} must be a Table II row and {paper!r} one of the paper's "
                             f"({', '.join(PAPER_TABLE_II)})")
    if runs is None and evaluated is None and ablated is None:
        raise ValueError("training, evaluations, ablation: nothing to report (all empty)")
    written = []

    def text(name: str, content: str) -> None:
        written.append(atomic_write_bytes(out / name, content.encode()))
    if runs is not None:
        rows = table1(runs)
        text("table1.json", json.dumps(rows, indent=2))
        text("table1.md", table1_markdown(rows, captions["table1"]))
        for stem, figure in figures.items():
            picked = {name: runs[name] for name in figure["configurations"]}
            written.append(save_png(out / f"{stem}.png", reward_figure(picked, window, figure["title"])))
    if evaluated is not None:
        text("table2.json", json.dumps(evaluated, indent=2))
        text("table2.md", f"{captions['table2']}\n\n{table(evaluated)}\n{paper_table(evaluated, paper_rows)}")
    if ablated is not None:
        results, curves = ablated
        text("fcrno2_ablation.json", json.dumps(results, indent=2))
        text("fcrno2_ablation.md", f"{captions['ablation']}\n\n{ablation_table(results)}")
        for task, series in curves.items():
            if series:
                written.append(save_png(out / f"fcrno2_loss_{task}.png", loss_chart(series, task)))
    return written
