"""The unseen-room benchmark: the test protocol over a suite of rooms (procedural rooms that training never
uses, and the shipped test world), each policy beside the map-knowing oracle in the same room.

Per room it writes what `evaluate` writes (under `rooms/<room>/`); over the suite, `summary.json` with each
policy's finished fraction, median steps / oracle steps and median bump events per run, `rooms.json` with
every room's rows, and one picture per policy with its first run's route map in every room. A suite that was
stopped resumes: a room already evaluated into the same `out` with the same settings is read back, not rerun.
"""

from __future__ import annotations

import json
from concurrent.futures import ThreadPoolExecutor
from dataclasses import asdict, dataclass
from pathlib import Path

import numpy as np

from cleannav import measures
from cleannav.digests import code_stamp, spec_digest, world_digest
from cleannav.evaluation.protocol import Protocol, evaluate, file_stem, run_caption
from cleannav.evaluation.rows import Variants, checked_rows
from cleannav.files import atomic_write_bytes, save_png
from cleannav.report.route_map import route_grid
from cleannav.report.tables import shares_cell
from cleannav.statistics import finite_or_none, room_bootstrap
from envs import World, load_world
from envs.apartments import generate_apartment
from envs.layouts import TRAINING_ROOM_SEEDS
from envs.procedural import generate_room


@dataclass(frozen=True)
class UnseenSuite:
    """`rooms` procedural rooms of seeds `first_seed`, `first_seed + 1`, ... (at or above
    `TRAINING_ROOM_SEEDS`, so never a training room), then the shipped `test` world when `with_test`."""

    rooms: int = 20
    first_seed: int = TRAINING_ROOM_SEEDS
    with_test: bool = True

    def worlds(self) -> list[World]:
        if self.first_seed < TRAINING_ROOM_SEEDS:
            raise ValueError(
                f"unseen.first_seed: {self.first_seed} is a training room's seed; the unseen suite "
                f"starts at {TRAINING_ROOM_SEEDS} or above"
            )
        rooms = [generate_room(self.first_seed + k, name=f"unseen_{self.first_seed + k}") for k in range(self.rooms)]
        return rooms + ([load_world("test")] if self.with_test else [])


APARTMENT_SEEDS = 2_000_000
"""The apartments suite's first seed: training apartments keep to seeds below `TRAINING_ROOM_SEEDS`."""


@dataclass(frozen=True)
class ApartmentSuite:
    """`rooms` apartments (`envs.apartments`) of seeds `first_seed`, `first_seed + 1`, ... (at or above
    `TRAINING_ROOM_SEEDS`, so never a training apartment)."""

    rooms: int = 20
    first_seed: int = APARTMENT_SEEDS

    def worlds(self) -> list[World]:
        if self.first_seed < TRAINING_ROOM_SEEDS:
            raise ValueError(
                f"apartments.first_seed: {self.first_seed} is a training apartment's seed; the apartments suite "
                f"starts at {TRAINING_ROOM_SEEDS} or above"
            )
        return [generate_apartment(self.first_seed + k) for k in range(self.rooms)]


VALIDATION_SEEDS = 990_000
"""The validation suite's first seed: training rooms' and apartments' seeds (below `TRAINING_ROOM_SEEDS`) that a run
draws with odds of about one in a thousand over a thousand episodes."""


@dataclass(frozen=True)
class ValidationSuite:
    """`rooms` procedural rooms and `rooms` apartments of the training seeds `first_seed`, `first_seed + 1`, ...: the
    rooms a learning curve is measured in while the unseen suites stay unseen."""

    rooms: int = 3
    first_seed: int = VALIDATION_SEEDS

    def worlds(self) -> list[World]:
        if not 0 <= self.first_seed <= TRAINING_ROOM_SEEDS - self.rooms:
            raise ValueError(
                f"validation.first_seed: {self.first_seed} gives rooms outside the training seeds "
                f"(0 .. {TRAINING_ROOM_SEEDS - 1})"
            )
        seeds = range(self.first_seed, self.first_seed + self.rooms)
        rooms = [generate_room(seed, name=f"validation_room_{seed}") for seed in seeds]
        return rooms + [generate_apartment(seed, name=f"validation_apartment_{seed}") for seed in seeds]


def suite_worlds(suite: str, unseen: UnseenSuite, apartments: ApartmentSuite = ApartmentSuite()) -> list[World]:
    """`unseen` or `apartments` (the fixed suites), or a folder: every world file in it, by name."""
    if suite == "unseen":
        return unseen.worlds()
    if suite == "apartments":
        return apartments.worlds()
    folder = Path(suite).expanduser()
    files = sorted([*folder.glob("*.yaml"), *folder.glob("*.yml")]) if folder.is_dir() else []
    if not files:
        raise ValueError(
            f"suite: expected 'unseen', 'apartments' or a folder of world files, got {suite!r} "
            f"({'no .yaml files in it' if folder.is_dir() else 'not a folder'})"
        )
    return [load_world(f) for f in files]


def evaluate_suite(
    worlds: list[World],
    specs: list[str],
    out: Path,
    protocol: Protocol,
    variants: Variants = Variants(),
    *,
    bars: bool = False,
    progress=None,
    pool=None,
) -> dict:
    """Every policy (and the oracle) `protocol.runs` times in every room; returns and writes the summary. On `pool`
    (`run_pool`) every room's runs go to the workers at once (a thread here per room collects them)."""
    specs = [*specs, *(["oracle"] if "oracle" not in specs else [])]
    check_names(worlds)
    checked_rows(specs, variants, protocol.eyes)  # every row's errors before any room runs
    common = settings(specs, protocol, variants)

    def room(world: World) -> dict:
        folder, stamp = out / "rooms" / world.name, {**common, "room": world_digest(world)}
        done = read_room(folder, stamp)
        if done is not None:
            return done
        report = (lambda name, k, row: progress(f"{world.name}: {name}", k, row)) if progress else None
        result = evaluate(
            world, specs, folder, protocol, variants, progress=report, bars=bars and pool is None, pool=pool
        )
        atomic_write_bytes(folder / SETTINGS, json.dumps(stamp, indent=2).encode())
        return result

    if pool is None:
        rooms = {world.name: room(world) for world in worlds}
    else:
        with ThreadPoolExecutor(len(worlds)) as threads:
            rooms = dict(zip([w.name for w in worlds], threads.map(room, worlds)))
    table = room_rows(rooms)
    summary = {
        "rooms": len(worlds),
        "runs_per_room": protocol.runs,
        "max_steps": protocol.max_steps,
        "policies": summarize(rooms),
        "worlds": [w.name for w in worlds],
    }
    atomic_write_bytes(out / "rooms.json", json.dumps(table, indent=2).encode())
    atomic_write_bytes(out / "summary.json", json.dumps(summary, indent=2).encode())
    atomic_write_bytes(out / "summary.md", summary_table(summary).encode())
    for policy in summary["policies"]:
        first = [rooms[w.name][policy]["runs"][0] for w in worlds]
        save_png(
            out / f"route_maps_{file_stem(policy)}.png",
            route_grid([r["route_map"] for r in first], [(w.name, _run_label(r)) for w, r in zip(worlds, first)]),
        )
    return summary


def check_names(worlds: list[World]) -> None:
    """A clear error naming both files when two rooms share a name (each room's files go in a folder of its name)."""
    seen: dict[str, World] = {}
    for world in worlds:
        if world.name in seen:
            raise ValueError(
                f"suite: {seen[world.name].path} and {world.path} are both named {world.name!r}; each room of a suite "
                f"needs its own name"
            )
        seen[world.name] = world


def _run_label(run: dict) -> str:
    """How a room's first run went, under its tile: "run 1: stuck, 377 steps, 1 bump"."""
    return f"run 1: {run_caption(run)}"


SETTINGS = "suite_settings.json"
"""A finished room's settings, beside its results.json, to resume a stopped suite."""


def settings(specs: list[str], protocol: Protocol, variants: Variants) -> dict:
    """What every room's results depend on: the policies (each with a digest of its file), the protocol, the scripted
    eyes' file and the code (`cleannav.digests.code_stamp`); a room's stamp adds the room itself (`world_digest`).
    Read once a suite: the digests hash every policy file."""
    return {
        "policies": [{"spec": spec, "sha256": spec_digest(spec)} for spec in specs],
        "runs": protocol.runs,
        "max_steps": protocol.max_steps,
        "seed": protocol.seed,
        "stuck": asdict(protocol.stuck),
        "variants": {k: list(v) for k, v in asdict(variants).items()},
        "contact": protocol.contact,
        "lockstep": protocol.lockstep,
        "eyes": {"path": protocol.eyes, "sha256": spec_digest(protocol.eyes)},
        "code": code_stamp(),
    }


def read_room(folder: Path, stamp: dict) -> dict | None:
    """The room's results from an earlier, finished evaluation with the same settings and a row for every policy;
    None otherwise, saying in one line why a saved room is run again."""
    try:
        saved = json.loads((folder / SETTINGS).read_text())
        results = json.loads((folder / "results.json").read_text())
    except (OSError, ValueError):
        return None
    changed = [key for key in stamp if saved.get(key) != stamp[key]] if isinstance(saved, dict) else ["the file"]
    if not changed and isinstance(results, dict) and "oracle" in results:
        return results
    why = f"{', '.join(changed)} changed" if changed else "its results lack the oracle's row"
    print(f"{folder.name}: run again ({why} since it was saved)", flush=True)
    return None


def _oracle_steps(room: dict) -> float:
    return float(np.mean([r["steps"] for r in room["oracle"]["runs"]]))


def room_rows(rooms: dict[str, dict]) -> list[dict]:
    """One row per room and policy: every measure's average (`measures.MEASURES`; steps over the finished runs),
    the runs' outcomes, the oracle's mean steps in that room and the ratio of the two."""
    rows = []
    for name, room in rooms.items():
        oracle = _oracle_steps(room)
        for policy, result in room.items():
            averages = {m.key: result["averages"].get(m.key) for m in measures.MEASURES}
            rows.append(
                {
                    "room": name,
                    "policy": policy,
                    **averages,
                    "outcomes": [r["outcome"] for r in result["runs"]],
                    "oracle_steps": oracle,
                    "steps_over_oracle": averages["steps"] / oracle if averages["steps"] is not None else None,
                }
            )
    return rows


def summarize(rooms: dict[str, dict]) -> dict:
    """Per policy over all rooms and runs: the finished fraction, then the median of each suite measure's run
    values (`measures.suite_measures`: steps / the oracle's steps, a run that did not finish counting as infinitely
    long, so None when the median run did not finish; bump events a run), each with its 95 % bootstrap interval over
    rooms (`cleannav.statistics.room_bootstrap`; None for an infinite end), and who drove (each part's mean share of
    the steps)."""
    out = {}
    for policy in next(iter(rooms.values())):
        per_room = [[(run, _oracle_steps(room)) for run in room[policy]["runs"]] for room in rooms.values()]
        runs = [pair for room in per_room for pair in room]
        finished = [[float(run["finished"]) for run, _ in room] for room in per_room]
        out[policy] = {
            "finished_fraction": float(np.mean([run["finished"] for run, _ in runs])),
            "finished_interval": list(room_bootstrap(finished, np.mean)),
            "runs": len(runs),
        }
        for measure in measures.suite_measures():
            values = [[measure.suite_value(run, oracle) for run, oracle in room] for room in per_room]
            out[policy][measure.suite_key] = finite_or_none(float(np.median(sum(values, []))))
            out[policy][f"{measure.suite_key}_interval"] = [
                finite_or_none(x) for x in room_bootstrap(values, np.median)
            ]
        out[policy]["who_drove"] = measures.WhoDrove.average([run.get("who_drove", {}) for run, _ in runs])
    return out


def summary_table(summary: dict) -> str:
    """The suite's summary as Markdown: the finished fraction and each suite measure's median, each with its 95 %
    interval over rooms, and who drove."""
    rooms, runs = summary["rooms"], summary["runs_per_room"]
    headings = ["policy", "finished [95 % interval]", *(m.suite_heading for m in measures.suite_measures())]
    lines = [
        f"{rooms} room{'s' * (rooms != 1)}, {runs} run{'s' * (runs != 1)} each, capped at {summary['max_steps']:,} "
        f"steps; [95 % bootstrap interval over rooms].",
        "",
        "| " + " | ".join([*headings, "who drove (share of steps)"]) + " |",
        "|---" * (len(headings) + 1) + "|",
    ]
    for policy, s in summary["policies"].items():
        low, high = s.get("finished_interval", (None, None))
        bracket = f" [{low:.0%}, {high:.0%}]" if low is not None else ""
        cells = [policy, f"{s['finished_fraction']:.0%}{bracket} of {s['runs']}"]
        for m in measures.suite_measures():
            interval = s.get(f"{m.suite_key}_interval")
            cells.append(m.suite_cell(s[m.suite_key]) + (f" [{_ends(m, interval)}]" if interval else ""))
        lines.append("| " + " | ".join([*cells, shares_cell(s.get("who_drove"))]) + " |")
    return "\n".join(lines) + "\n"


def _ends(measure, interval: list) -> str:
    """An interval's two ends as the measure writes its median (an infinite end: did not finish)."""
    return ", ".join(measure.suite_cell(x) if x is not None else "inf" for x in interval)
