"""The committed `results/`: the paper's experiments as measured tables and pictures, written from the runs' own
outputs (training checkpoints or policy files, evaluations' results.json, the FCRNO2 ablation's folder), never
typed by hand, so that `python recipes/report_results.py` regenerates every file.

- Table I: each configuration's setting (layout, k_a, views, perception) and training runs (one a seed):
  episodes, frames, updates, minutes and the mean reward of the first and last 50 episodes, with the mean and the
  spread (min to max) over seeds;
- Fig. 10: the configurations' reward curves (moving mean of 50 episodes; the mean over seeds, a +- std band), in
  the pictures the config names;
- Table II: the evaluations' rows side by side, and the paper's numbers beside ours;
- the FCRNO2 ablation (Section IV-C): the test metrics of every variant and its validation loss curves (Fig. 9), and its
  predictions on the same test frames (Fig. 8, `samples.png`, copied as it is);
- the unseen-room benchmark (`evaluate.py suite=unseen`): every suite's policies side by side (finished fraction,
  median steps / oracle, median bump events, the shipped test world's runs), and each trained robot's route maps;
  the held-out suites (other rooms that no setting was chosen on) in a table and a maps folder of their own.

Each input's figures are also kept as a small digest under `results/digests/<kind>/<name>.json` (a training run's
setting, summary and per-episode rewards; an evaluation's results.json; the ablation's metrics and loss curves),
refreshed whenever the input is read. An input whose run folder is gone (run folders live outside the work tree,
and a machine can lose them) is read from its digest instead, so the committed tables regenerate without it. A
digest recovered from an earlier table may lack the curves (`rewards`, `curves`: null): its rows are reported, and
a picture that needs them is an error naming the run.
"""

from __future__ import annotations

import functools
import json
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Callable, Optional

import cv2
import numpy as np
from omegaconf import MISSING

from cleannav.checkpoints import CheckpointError, load_checkpoint, require
from cleannav.configs import COUNT, ranged, register
from cleannav.d3qn.policy_file import load_robot
from cleannav.evaluation.compare import paired_runs_of, suite_rows
from cleannav.evaluation.policies import BUILTIN
from cleannav.evaluation.protocol import file_stem
from cleannav.fcrno2.network import CHECKPOINT_KIND as FCRNO2_KIND
from cleannav.files import atomic_write_bytes, read_png, save_png
from cleannav.report.charts import line_chart, seeds_chart
from cleannav.report.tables import PAPER_TABLE_II, ablation_table, paper_table, suite_table, table

SOURCE = "recipes/config/report_results.yaml (with its overrides)"


@dataclass
class Captions:
    """What each table's runs were: where their settings differ from the paper's, and the protocol."""

    table1: str = MISSING
    table2: str = MISSING
    ablation: str = MISSING
    suite: str = MISSING
    heldout: str = MISSING
    apartments: str = MISSING


@dataclass
class ReportResultsConfig:
    """`recipes/config/report_results.yaml`: where the runs are (`root`, for the paths below) and where to
    write; Table I's configurations, each a list of training runs (run folders, checkpoints or policy files; one
    a seed); Table II's evaluation folders, and the paper's row beside a row of another name (`paper_rows`); the
    FCRNO2 ablation's folder; the unseen-room suites' folders (`suites`, rows in order), the held-out suites'
    (`heldout_suites`: other rooms, compared among themselves) and the apartments suites' (`apartments_suites`:
    homes of several rooms, `suite=apartments`); the reward curves' pictures (`figures`, by file
    stem; null: one Fig. 10 of every configuration) and window; the tables' captions."""

    root: str = MISSING
    out: str = MISSING
    training: dict[str, list[str]] = MISSING
    evaluations: list[str] = MISSING
    ablation: Optional[str] = None
    suites: list[str] = field(default_factory=list)
    heldout_suites: list[str] = field(default_factory=list)
    apartments_suites: list[str] = field(default_factory=list)
    paper_rows: dict[str, str] = field(default_factory=dict)
    figures: Optional[dict[str, Any]] = None  # {title, configurations}, checked by pick_figures
    window: int = ranged(**COUNT)
    captions: Captions = MISSING


register(ReportResultsConfig, "report_results_schema")


def _path(value: str) -> Path:
    return Path(value).expanduser()


DIGESTS = "digests"  # results/digests/: every input's digest
TRAINING_KEYS = ("source", "setting", "summary", "rewards")


def digest_name(source: str) -> str:
    """A run's digest name: its folder's (a run folder, or the folder of its checkpoint.pt) or its file's stem."""
    path = _path(source)
    return path.parent.name if path.name == "checkpoint.pt" else path.stem if path.suffix == ".pt" else path.name


def read_or_digest(label: str, source: Path, digest: Path, read: Callable[[], Any], keys: tuple = ()) -> Any:
    """An input's figures from its own output when it exists, else from its digest (which must hold `keys`); a
    clear error naming `label` and both files when neither reads."""
    if source.exists():
        return read()
    try:
        kept = json.loads(digest.read_text())
    except FileNotFoundError:
        raise ValueError(f"{label}: {source} does not exist and there is no digest {digest}") from None
    except (OSError, ValueError) as err:
        raise ValueError(f"{label}: {digest}: not a readable digest ({err})") from err
    missing = [k for k in keys if k not in kept]
    if missing:
        raise ValueError(f"{label}: {digest}: the digest lacks {', '.join(missing)}")
    return kept


def read_training(groups: dict[str, list[str]], digests: Path) -> dict[str, list[dict]]:
    """Each configuration's runs as (source, setting, training summary, per-episode rewards), from the run or
    its digest `digests/training/<name>.json`; a run that does not load, or two runs of one name, is a clear
    error naming the configuration and the file."""
    out, origin = {}, {}
    for name, runs in groups.items():
        if not runs:
            raise ValueError(f"training.{name}: expected at least one run")
        out[name] = []
        for run in runs:
            stem = digest_name(run)
            if origin.setdefault(stem, run) != run:
                raise ValueError(f"training.{name}: {run} and {origin[stem]} share the digest name {stem!r}")
            out[name].append(
                read_or_digest(
                    f"training.{name}",
                    _path(run),
                    digests / "training" / f"{stem}.json",
                    functools.partial(_training_run, run, f"training.{name}"),
                    TRAINING_KEYS,
                )
            )
    return out


def _training_run(run: str, label: str) -> dict:
    """A training run's record from its folder's checkpoint, a checkpoint or a policy file."""
    source = _path(run) / "checkpoint.pt" if _path(run).is_dir() else _path(run)
    try:
        robot = load_robot(source, with_fcrno2=False)
        require(source, {"kind": "D3QNI2", "config": robot.config}, SETTING_FIELDS)
    except CheckpointError as err:
        raise ValueError(f"{label}: {err}") from err
    return {
        "source": run,
        "setting": setting(robot.config),
        "summary": robot.training["summary"],
        "rewards": [round(float(r), 4) for r in robot.training["rewards"]],
    }


SETTING_FIELDS = (
    "config.layout.kind",
    "config.reward",
    "config.model.views",
    "config.perception.name",
    "config.replay.name",
)
"""The config fields `setting` reads."""


def setting(config: dict) -> dict:
    """Table I's columns of what a run learned in (the paper's layout and k_a, the Q-network's views), from what
    perception and with what replay."""
    return {
        "layout": config["layout"]["kind"],
        "k_a": config["reward"].get("k_a", "-"),
        "views": "+".join(config["model"]["views"]),
        "perception": config["perception"]["name"],
        "replay": config["replay"]["name"],
    }


def _spread(values: list[float]) -> dict:
    return {"mean": float(np.mean(values)), "min": float(np.min(values)), "max": float(np.max(values))}


def table1(runs: dict[str, list[dict]]) -> dict[str, dict]:
    """Per configuration: its first run's setting, every run's summary, and the mean and spread of its figures
    over the runs."""
    keys = ("episodes", "frames", "updates", "minutes", "reward_first_50", "reward_last_50")
    return {
        name: {
            "runs": [{"source": r["source"], **r["summary"]} for r in group],
            **group[0]["setting"],
            "machine": machines(group),
            **{k: _spread([r["summary"][k] for r in group]) for k in keys},
        }
        for name, group in runs.items()
    }


def machines(group: list[dict]) -> str:
    """The machines a configuration's runs trained on, each once, in run order ("not recorded" for a run older
    than the record)."""
    names = [r["summary"].get("machine") or "not recorded" for r in group]
    return "; ".join(dict.fromkeys(names))


def table1_markdown(rows: dict[str, dict], caption: str) -> str:
    """Table I's training figures as Markdown: a value, or the mean with the min-max over seeds."""

    def cell(s: dict, fmt: str) -> str:
        mean = format(s["mean"], fmt)
        return mean if s["min"] == s["max"] else f"{mean} ({format(s['min'], fmt)} to {format(s['max'], fmt)})"

    lines = [
        caption,
        "",
        "| configuration | layout | k_a | views | perception | replay | seeds | episodes | frames | "
        "updates | training minutes | machine | mean reward, episodes 1-50 | mean reward, last 50 episodes |",
        "|---" * 14 + "|",
    ]
    for name, r in rows.items():
        lines.append(
            f"| {name} | {r.get('layout', '-')} | {r.get('k_a', '-')} | {r.get('views', '-')} | "
            f"{r.get('perception', '-')} | {r.get('replay', '-')} | {len(r['runs'])} | "
            f"{cell(r['episodes'], ',.0f')} | "
            f"{cell(r['frames'], ',.0f')} | {cell(r['updates'], ',.0f')} | {cell(r['minutes'], '.1f')} | "
            f"{r['machine']} | "
            f"{cell(r['reward_first_50'], '+.2f')} | {cell(r['reward_last_50'], '+.2f')} |"
        )
    return "\n".join(lines) + "\n"


def reward_figure(runs: dict[str, list[dict]], window: int, title: str) -> np.ndarray:
    """The reward curves of these configurations (`seeds_chart`: the mean over seeds, a +- std band), each over
    its runs that kept their per-episode rewards (`check_curves`), named `x (k of n seeds' curves)` when a
    digest recovered from a table lost the others'."""
    kept = {name: [r["rewards"] for r in group if r["rewards"] is not None] for name, group in runs.items()}
    named = {
        name if len(kept[name]) == len(group) else f"{name} ({len(kept[name])} of {len(group)} seeds' curves)": kept[
            name
        ]
        for name, group in runs.items()
    }
    seeds = " over seeds (band: +- std)" if any(len(c) > 1 for c in named.values()) else ", one seed each"
    return seeds_chart(named, window, f"training reward, {title}: mean of {window} episodes{seeds}")


def pick_figures(figures: dict[str, dict] | None, configurations: list[str]) -> dict[str, dict]:
    """Each picture's title and configurations (None: one `fig10_rewards` of all; {}: no picture); a
    configuration that Table I does not have is an error naming the picture."""
    if figures is None:
        return {"fig10_rewards": {"title": "paper Fig. 10", "configurations": configurations}}
    for stem, figure in figures.items():
        if not isinstance(figure, dict) or set(figure) != {"title", "configurations"}:
            raise ValueError(f"figures.{stem}: expected {{title, configurations}}, got {figure!r}")
        unknown = [c for c in figure["configurations"] if c not in configurations]
        if unknown or not figure["configurations"]:
            raise ValueError(
                f"figures.{stem}.configurations: {unknown or 'empty'} not among training's {', '.join(configurations)}"
            )
    return figures


def check_curves(figures: dict[str, dict], runs: dict[str, list[dict]]) -> None:
    """Every configuration a picture draws has a run with its per-episode rewards (a digest recovered from a
    table may not)."""
    for stem, figure in figures.items():
        lost = [c for c in figure["configurations"] if all(r["rewards"] is None for r in runs[c])]
        if lost:
            sources = [r["source"] for c in lost for r in runs[c]]
            raise ValueError(
                f"figures.{stem}: no per-episode rewards for {', '.join(sources)} (their digests hold "
                f"the summary only); draw the picture without {', '.join(lost)}"
            )


def with_contact(name: str, contact: str) -> str:
    """A row's name with its contact model when that is not `stop` (`x contact=slide`)."""
    return name if contact == "stop" else f"{name} contact={contact}"


def read_evaluations(folders: list[str], digests: Path) -> tuple[dict[str, dict], dict[str, dict]]:
    """The rows of every evaluation's results.json (or its digest `digests/evaluations/<folder name>.json`), in
    order, a row run with another contact model than `stop` named with it (`x contact=slide`: the same robot
    under both models is two rows); a row name twice is an error naming both files. Also each folder's results,
    by digest name."""
    rows, origin, kept, names = {}, {}, {}, {}
    for k, folder in enumerate(folders):
        path, stem = _path(folder) / "results.json", digest_name(folder)
        if names.setdefault(stem, folder) != folder:
            raise ValueError(f"evaluations[{k}]: {folder} and {names[stem]} share the digest name {stem!r}")
        results = kept[stem] = read_or_digest(
            f"evaluations[{k}]",
            _path(folder),
            digests / "evaluations" / f"{stem}.json",
            functools.partial(_results_json, path, f"evaluations[{k}]"),
        )
        for name, row in results.items():
            name = with_contact(name, row.get("contact", "stop"))
            if name in rows:
                raise ValueError(f"evaluations[{k}]: {path}: row {name!r} is already in {origin[name]}")
            rows[name], origin[name] = row, path
    return rows, kept


def _results_json(path: Path, label: str) -> dict:
    try:
        return json.loads(path.read_text())
    except (OSError, ValueError) as err:
        raise ValueError(f"{label}: {path}: not a readable results.json ({err})") from err


def read_ablation(folder: str, digests: Path) -> dict:
    """The ablation's test metrics (its results.json) and each variant's validation loss curves (`loss_curves`),
    or its digest `digests/ablation/<folder name>.json`, as {results, curves}."""
    path = _path(folder)

    def read() -> dict:
        try:
            results = json.loads((path / "results.json").read_text())
        except (OSError, ValueError) as err:
            raise ValueError(f"ablation: {path / 'results.json'}: not a readable ablation result ({err})") from err
        try:
            return {"results": results, "curves": loss_curves(path, list(results))}
        except CheckpointError as err:
            raise ValueError(f"ablation: {err}") from err

    return read_or_digest(
        "ablation", path, digests / "ablation" / f"{digest_name(folder)}.json", read, ("results", "curves")
    )


SUITE_KEYS = ("summary", "rooms", "settings")
SUITE_PROTOCOL = ("rooms", "runs_per_room", "max_steps", "worlds")
"""What two suites must share for their medians to be compared."""


SUITE_SETS = {
    "suites": ("suite", "unseen_suite", "unseen_maps"),
    "heldout_suites": ("heldout", "unseen_suite_heldout", "unseen_maps_heldout"),
    "apartments_suites": ("apartments", "apartments_suite", "apartments_maps"),
}
"""Each set of suites compared among themselves: its caption, its table's file stem and its maps folder."""


def read_suites(folders: list[str], digests: Path, label: str) -> tuple[dict[str, dict], dict[str, dict]]:
    """Every suite's policies in order (its summary figures, contact model and its runs in the shipped `test`
    world), a row run under `slide` named with it, the oracle once (the first suite's); a suite of other rooms,
    runs or step cap than the first, or a row name twice, is an error naming both folders. Also each folder's
    record (summary.json, rooms.json, its protocol settings) by digest name, from `digests/suites/<name>.json`
    when the folder is gone."""
    rows, kept, first = {}, {}, None
    for k, folder in enumerate(folders):
        stem = digest_name(folder)
        if stem in kept:
            raise ValueError(f"{label}[{k}]: {folder} shares the digest name {stem!r} with an earlier suite")
        record = kept[stem] = read_or_digest(
            f"{label}[{k}]",
            _path(folder),
            digests / "suites" / f"{stem}.json",
            functools.partial(_suite_folder, _path(folder), f"{label}[{k}]"),
            SUITE_KEYS,
        )
        protocol = {key: record["summary"][key] for key in SUITE_PROTOCOL}
        first = first or (folder, protocol)
        if protocol != first[1]:
            raise ValueError(
                f"{label}[{k}]: {folder} ran other rooms, runs or step cap than {first[0]}; their "
                f"medians do not compare"
            )
        contact = record["settings"].get("contact", "stop")
        for policy, figures in record["summary"]["policies"].items():
            name = with_contact(policy, contact)
            if policy == "oracle" and any(r.startswith("oracle") for r in rows):
                continue
            if name in rows:
                raise ValueError(f"{label}[{k}]: {folder}: row {name!r} is already in {rows[name]['suite']}")
            test = [r for r in record["rooms"] if r["room"] == "test" and r["policy"] == policy]
            rows[name] = {**figures, "contact": contact, "suite": folder, "test_world": test[0] if test else None}
    return rows, kept


def read_suite_sets(sets: dict[str, list[str]], digests: Path) -> dict[str, tuple[dict, dict, dict]]:
    """Each non-empty set of `SUITE_SETS`: its rows, its folders' records and its route-map pictures; a folder's
    digest name in two sets is an error naming both (they would share one digest file)."""
    read = {key: read_suites(folders, digests, key) for key, folders in sets.items() if folders}
    owner = {}
    for key, (_, records) in read.items():
        for stem in records:
            if stem in owner:
                raise ValueError(f"{owner[stem]}, {key}: both hold a folder of the digest name {stem!r}")
            owner[stem] = key
    return {
        key: (rows, records, suite_maps(sets[key], records, key, SUITE_SETS[key][2]))
        for key, (rows, records) in read.items()
    }


def _suite_folder(folder: Path, label: str) -> dict:
    """A suite's summary.json, rooms.json and the protocol its first room ran with (its suite_settings.json,
    less that room's digest)."""
    try:
        summary = json.loads((folder / "summary.json").read_text())
        rooms = json.loads((folder / "rooms.json").read_text())
        settings = json.loads((folder / "rooms" / summary["worlds"][0] / "suite_settings.json").read_text())
    except (OSError, ValueError, KeyError, IndexError) as err:
        raise ValueError(
            f"{label}: {folder}: not a finished suite (summary.json, rooms.json and its rooms' "
            f"suite_settings.json: {err})"
        ) from err
    settings.pop("room", None)
    return {
        "summary": summary,
        "rooms": rooms,
        "settings": settings,
        "runs": paired_runs_of(suite_rows(folder, label)[0]),
    }


def _picture(path: Path, label: str) -> np.ndarray:
    """An input picture, or an error naming the config field and the file."""
    try:
        return read_png(path)
    except FileNotFoundError as err:
        raise ValueError(f"{label}: {err}") from err


def suite_maps(folders: list[str], records: dict[str, dict], label: str, maps_dir: str) -> dict[str, np.ndarray]:
    """Each trained robot's route maps in every room of a suite whose folder is here, at half size, by the
    file name they go to, `<maps_dir>/<policy>.png` (the blind policies' are left out; a suite read from its
    digest keeps the picture already committed)."""
    maps = {}
    for k, folder in enumerate(folders):
        for policy in records[digest_name(folder)]["summary"]["policies"]:
            picture = _path(folder) / f"route_maps_{file_stem(policy)}.png"
            if policy not in BUILTIN and picture.exists():
                image = _picture(picture, f"{label}[{k}]")
                maps[f"{maps_dir}/{file_stem(policy)}.png"] = cv2.resize(
                    image, (image.shape[1] // 2, image.shape[0] // 2), interpolation=cv2.INTER_AREA
                )
    return maps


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
    """One task's validation loss curves of every variant (paper Fig. 9)."""
    return line_chart(series, f"FCRNO2 validation {task} loss (paper Fig. 9)", "training images seen", "loss")


def write_results(
    out: Path,
    training: dict[str, list[str]],
    evaluations: list[str],
    ablation: str | None,
    window: int,
    captions: dict[str, str],
    paper_rows: dict[str, str] | None = None,
    figures: dict[str, dict] | None = None,
    suites: list[str] | None = None,
    heldout_suites: list[str] | None = None,
    apartments_suites: list[str] | None = None,
) -> list[Path]:
    """Read every input first (a bad one fails before anything is written), then write the files and every
    input's digest under `out/digests/`; returns them."""
    digests = out / DIGESTS
    figures = pick_figures(figures, list(training)) if training else {}
    runs = read_training(training, digests) if training else None
    evaluated, kept = read_evaluations(evaluations, digests) if evaluations else (None, {})
    ablated = read_ablation(ablation, digests) if ablation else None
    sets = {"suites": suites, "heldout_suites": heldout_suites, "apartments_suites": apartments_suites}
    suited = read_suite_sets({key: folders or [] for key, folders in sets.items()}, digests)
    fig8 = _path(ablation) / "samples.png" if ablation else None  # a folder gone keeps the committed picture
    samples = _picture(fig8, "ablation") if fig8 is not None and fig8.exists() else None
    check_curves(figures, runs or {})
    for ours, paper in (paper_rows or {}).items():
        if ours not in (evaluated or {}) or paper not in PAPER_TABLE_II:
            raise ValueError(
                f"paper_rows.{ours}: {ours!r} must be a Table II row and {paper!r} one of the paper's "
                f"({', '.join(PAPER_TABLE_II)})"
            )
    if runs is None and evaluated is None and ablated is None and not suited:
        raise ValueError("training, evaluations, ablation, suites: nothing to report (all empty)")
    written = []

    def text(name: str, content: Any) -> None:  # a table's JSON indented; a digest on one line (it holds curves)
        content = content if isinstance(content, str) else json.dumps(content, indent=None if "/" in name else 2)
        written.append(atomic_write_bytes(out / name, content.encode()))

    if runs is not None:
        rows = table1(runs)
        text("table1.json", rows)
        text("table1.md", table1_markdown(rows, captions["table1"]))
        for stem, figure in figures.items():
            picked = {name: runs[name] for name in figure["configurations"]}
            written.append(save_png(out / f"{stem}.png", reward_figure(picked, window, figure["title"])))
        for group in runs.values():
            for run in group:
                text(f"{DIGESTS}/training/{digest_name(run['source'])}.json", run)
    if evaluated is not None:
        text("table2.json", evaluated)
        text("table2.md", f"{captions['table2']}\n\n{table(evaluated)}\n{paper_table(evaluated, paper_rows)}")
        for name, results in kept.items():
            text(f"{DIGESTS}/evaluations/{name}.json", results)
    if ablated is not None:
        text("fcrno2_ablation.json", ablated["results"])
        text("fcrno2_ablation.md", f"{captions['ablation']}\n\n{ablation_table(ablated['results'])}")
        for task, series in (ablated["curves"] or {}).items():
            if series:
                written.append(save_png(out / f"fcrno2_loss_{task}.png", loss_chart(series, task)))
        if samples is not None:
            written.append(save_png(out / "fcrno2_samples.png", samples))
        text(f"{DIGESTS}/ablation/{digest_name(ablation)}.json", ablated)
    for key, (rows, records, maps) in suited.items():
        caption, stem, _ = SUITE_SETS[key]
        text(f"{stem}.json", rows)
        text(f"{stem}.md", f"{captions[caption]}\n\n{suite_table(rows)}")
        for name, record in records.items():
            text(f"{DIGESTS}/suites/{name}.json", record)
        written += [save_png(out / name, image) for name, image in maps.items()]
    return written
