"""The whole pipeline, stage by stage (collect, FCRNO2, D3QNI2, evaluate, report), for `make demo`
and the paper reproduction. A stage whose output is already there is reused (or resumed), so a run
that was stopped picks up where it was; each stage's config is the recipe's own YAML plus overrides.
"""

from __future__ import annotations

import json
from pathlib import Path

from hydra import compose
from omegaconf import DictConfig, OmegaConf

from cleannav.d3qn.training import summarize, train_d3qn
from cleannav.fcrno2.dataset import CollectConfig, collect
from cleannav.evaluation.protocol import evaluate
from cleannav.report.tables import paper_table, table
from cleannav.fcrno2.training import train_fcrno2
from cleannav.files import atomic_write_bytes
from envs import load_world

def _overrides(values: dict, prefix: str = "") -> list[str]:
    """Nested settings as hydra override strings: {"optim": {"epochs": 4}} -> ["optim.epochs=4"]."""
    out = []
    for key, value in values.items():
        if isinstance(value, dict) and key != "experiment":
            out += _overrides(value, f"{prefix}{key}.")
        else:
            out.append(f"{prefix}{key}={value if isinstance(value, str) else json.dumps(value)}")
    return out


def ensure_dataset(settings: dict | DictConfig, out: Path) -> Path:
    """The stage's dataset: collected, or reused when a finished one is there."""
    if (out / "meta.json").exists():
        return out
    return collect(CollectConfig(**_plain(settings, {})), out)


def _plain(settings: dict | DictConfig, extra: dict) -> dict:
    base = OmegaConf.to_container(settings, resolve=True) if isinstance(settings, DictConfig) else dict(settings)
    return {**base, **extra}


def ensure_fcrno2(settings: dict | DictConfig, **extra) -> tuple[Path, dict]:
    """Train (or resume, or reuse) an FCRNO2; returns its checkpoint and metrics."""
    cfg = compose("train_fcrno2", overrides=_overrides(_plain(settings, extra)))
    out = Path(cfg.out)
    if (out / "metrics.json").exists():
        return out / "checkpoint.pt", json.loads((out / "metrics.json").read_text())
    cfg.resume = (out / "checkpoint.pt").exists()
    return out / "checkpoint.pt", train_fcrno2(cfg)


def ensure_d3qn(settings: dict | DictConfig, **extra) -> Path:
    """Train (or resume) a D3QNI2 to its episode count; returns its checkpoint."""
    cfg = compose("train_d3qn", overrides=_overrides(_plain(settings, extra)))
    out = Path(cfg.out)
    done = out / "training.json"
    if not done.exists():
        cfg.resume = (out / "checkpoint.pt").exists()
        summary = summarize(train_d3qn(cfg))
        atomic_write_bytes(done, json.dumps(summary, indent=2).encode())
    return out / "checkpoint.pt"


def evaluate_and_report(world: str, policies: dict[str, str], runs: int, max_steps: int, out: Path,
                        title: str, notes: str, with_paper: bool = False) -> Path:
    """Evaluate the named policies (name: spec) and write `out/report.md`."""
    results = evaluate(load_world(world), list(policies.values()), runs, out, max_steps)
    named = dict(zip(policies, results.values()))
    lines = [f"# {title}", "", notes, "", "## Test protocol (Table II columns)", "", table(named).rstrip(), ""]
    if with_paper:
        lines += ["## Beside the paper's Table II (Gazebo)", "", paper_table(named)]
    lines += ["## Dirt visited over steps", "", "![coverage](coverage.png)", "", "## Route maps", ""]
    for name, result in named.items():
        lines += [f"![{name} run {k + 1}]({Path(r['route_map']).relative_to(out)})" for k, r in enumerate(result["runs"])]
    report = atomic_write_bytes(out / "report.md", ("\n".join(lines) + "\n").encode())
    print(table(named))
    return report
