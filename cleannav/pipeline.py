"""The whole pipeline, stage by stage (collect, FCRNO2, D3QNI2, evaluate, report), for the paper
reproduction (`make reproduce`), and its evaluate-and-report stage, which the demo (`make demo`) shares. A
stage whose output is already there is reused (or resumed), so a run that was stopped picks up where it was.

One way to configure a stage: `stage_config` composes the stage's own recipe YAML with hydra, its groups,
schema and presets included, plus the pipeline's overrides of it (`dataset:`, `fcrno2:`, `d3qn:`, `evaluate:`
in reproduce_paper.yaml; `evaluate:` in demo.yaml). `check_stages` composes and checks them all before the
first stage writes anything.
"""

from __future__ import annotations

import json
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Optional

from hydra import compose
from omegaconf import MISSING, DictConfig, OmegaConf

from cleannav.configs import COUNT, POSITIVE, check_config, ranged, register
from cleannav.d3qn.config import SOURCE as D3QN_SOURCE
from cleannav.d3qn.training import train_d3qn, training_summary
from cleannav.evaluation.config import SOURCE as EVALUATE_SOURCE
from cleannav.evaluation.protocol import Protocol, Variants, evaluate
from cleannav.fcrno2.config import SOURCE as FCRNO2_SOURCE
from cleannav.fcrno2.dataset import SOURCE as DATASET_SOURCE
from cleannav.fcrno2.dataset import collect, dataset_settings
from cleannav.fcrno2.training import train_fcrno2
from cleannav.files import atomic_write_bytes
from cleannav.report.document import write_report
from cleannav.report.tables import BUMP_DEFINITION, paper_table, table
from envs import load_world

STAGES = {
    "collect_dataset": DATASET_SOURCE,
    "train_fcrno2": FCRNO2_SOURCE,
    "train_d3qn": D3QN_SOURCE,
    "evaluate": EVALUATE_SOURCE,
}
"""Each stage's recipe and the file its errors name."""


@dataclass
class VideoConfig:
    """The demo's video: the first `steps` steps of the robot's first test run, every `every`-th step, at `fps`
    frames a second, scaled by `scale`."""

    steps: int = ranged(**COUNT)
    every: int = ranged(**COUNT)
    fps: int = ranged(**COUNT)
    scale: float = ranged(**POSITIVE)


@dataclass
class DemoUnseenConfig:
    """The demo's unseen rooms: the first `rooms` of the unseen suite (0: none), `runs` each, capped at
    `max_steps`."""

    rooms: int = ranged(0, integer=True)
    runs: int = ranged(**COUNT)
    max_steps: int = ranged(**COUNT)


@dataclass
class DemoConfig:
    """`recipes/config/demo.yaml`: the shipped robot to show, the learned navigator shown alone beside it (every
    action its network's; null: none), where to write, the evaluate stage's overrides, the video and the unseen
    rooms."""

    policy: str = MISSING
    navigator: Optional[str] = None
    out: str = MISSING
    evaluate: Any = field(default_factory=dict)
    video: VideoConfig = MISSING
    unseen: DemoUnseenConfig = MISSING


@dataclass
class ReproduceConfig:
    """`recipes/config/reproduce_paper.yaml`: each stage's overrides of its recipe's YAML and the Table I
    configurations to train."""

    out: str = MISSING
    dataset: Any = field(default_factory=dict)
    fcrno2: Any = field(default_factory=dict)
    d3qn: Any = field(default_factory=dict)
    evaluate: Any = field(default_factory=dict)
    experiments: list[str] = MISSING


@dataclass
class AblateNavigatorConfig:
    """`recipes/config/ablate_navigator.yaml`: variants of the navigator preset by name (each its own overrides of
    train_d3qn), the overrides of every variant's training (`train`) and of the evaluation (`evaluate`), each
    variant's budget of training minutes and the FCRNO2 every robot perceives with (`eyes`)."""

    out: str = MISSING
    budget_minutes: float = ranged(**POSITIVE)
    eyes: str = MISSING
    variants: dict[str, Any] = field(default_factory=dict)
    train: Any = field(default_factory=dict)
    evaluate: Any = field(default_factory=dict)


register(DemoConfig, "demo_schema")
register(ReproduceConfig, "reproduce_paper_schema")
register(AblateNavigatorConfig, "ablate_navigator_schema")


def overrides(values: dict | DictConfig, prefix: str = "") -> list[str]:
    """Nested settings as hydra override strings: {"optim": {"epochs": 4}} -> ["optim.epochs=4"]; a string
    at a group's key chooses the group's option ({"reward": "drive"} -> ["reward=drive"])."""
    if isinstance(values, DictConfig):
        values = OmegaConf.to_container(values, resolve=True)
    out = []
    for key, value in values.items():
        if isinstance(value, dict):
            out += overrides(value, f"{prefix}{key}.")
        else:
            out.append(f"{prefix}{key}={value if isinstance(value, str) else json.dumps(value)}")
    return out


def stage_config(recipe: str, *settings: dict | DictConfig, **extra: Any) -> DictConfig:
    """A stage's config: its recipe's YAML composed with each of `settings`, then `extra` (dotted keys), as
    overrides, checked against the recipe's schema."""
    cfg = compose(recipe, overrides=[o for s in (*settings, extra) for o in overrides(s)])
    check_config(cfg, STAGES[recipe])
    return cfg


def check_stages(cfg: DictConfig, source: str, experiments: list[str] | tuple[str, ...] = ()) -> None:
    """Check a pipeline config (`source` names its file), then compose and check every stage it has, all
    before anything is written."""
    check_config(cfg, source)
    if "dataset" in cfg:
        stage_config("collect_dataset", cfg.dataset)
        stage_config("train_fcrno2", cfg.fcrno2)
        for name in experiments or [None]:
            stage_config("train_d3qn", cfg.d3qn, **({"experiment": name} if name else {}))
    stage_config("evaluate", cfg.evaluate)


def ensure_dataset(settings: dict | DictConfig, out: Path) -> Path:
    """The stage's dataset: collected, or reused when a finished one is there."""
    if (out / "meta.json").exists():
        return out
    cfg = stage_config("collect_dataset", settings, out=str(out))
    return collect(dataset_settings(cfg), out, progress=cfg.progress)


def ensure_fcrno2(settings: dict | DictConfig, **extra: Any) -> tuple[Path, dict]:
    """Train (or resume, or reuse) an FCRNO2; returns its checkpoint and metrics."""
    cfg = stage_config("train_fcrno2", settings, **extra)
    out = Path(cfg.out)
    if (out / "metrics.json").exists():
        return out / "checkpoint.pt", json.loads((out / "metrics.json").read_text())
    cfg.resume = (out / "checkpoint.pt").exists()
    return out / "checkpoint.pt", train_fcrno2(cfg)


def ensure_d3qn(*settings: dict | DictConfig, budget_minutes: float | None = None, **extra: Any) -> Path:
    """Train (or resume) a D3QNI2 (`stage_config`'s settings) to its episode count or, with `budget_minutes`, to that
    many training minutes over all its starts (`train_d3qn`'s own `budget_minutes`); returns its checkpoint."""
    cfg = stage_config("train_d3qn", *settings, **extra)
    out = Path(cfg.out)
    done = out / "training.json"
    if not done.exists():
        cfg.resume = (out / "checkpoint.pt").exists()
        if budget_minutes is not None:
            cfg.budget_minutes = budget_minutes
        summary = training_summary(train_d3qn(cfg))
        atomic_write_bytes(done, json.dumps(summary, indent=2).encode())
    return out / "checkpoint.pt"


def evaluate_and_report(
    settings: dict | DictConfig,
    policies: dict[str, str],
    out: Path,
    title: str,
    notes: str,
    with_paper: bool = False,
    sections: str = "",
    recorder=None,
    pool=None,
) -> Path:
    """Evaluate the named policies (name: spec) by the evaluate stage's settings; write `out/report.md` and
    `out/report.html` (Table II, coverage, route maps, then the Markdown `sections`); returns the HTML page.
    `recorder`, `pool`: as `cleannav.evaluation.protocol.evaluate` takes them; `sections` may be a callable that
    gives the Markdown once the runs are done (a section computed alongside them)."""
    cfg = stage_config("evaluate", settings)
    results = evaluate(
        load_world(cfg.world),
        list(policies.values()),
        out,
        Protocol.from_config(cfg),
        Variants.from_config(cfg),
        names=list(policies),
        bars=cfg.progress_bars,
        recorder=recorder,
        pool=pool,
    )
    lines = [f"# {title}", "", notes, "", "## Test protocol (Table II columns)", "", table(results).rstrip(), ""]
    lines += (
        ["## Beside the paper's Table II (Gazebo)", "", paper_table(results)] if with_paper else [BUMP_DEFINITION, ""]
    )
    lines += ["## Dirt visited over steps", "", "![coverage chart](coverage.png)", "", "## Route maps", ""]
    for name, result in results.items():
        lines += [
            " ".join(
                f"![{name} run {k + 1}]({Path(r['route_map']).relative_to(out)})" for k, r in enumerate(result["runs"])
            ),
            "",
        ]
    sections = sections() if callable(sections) else sections
    _, page = write_report(out, "\n".join(lines) + "\n" + sections, title)
    print(table(results))
    return page
