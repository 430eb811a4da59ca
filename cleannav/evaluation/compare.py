"""A paired comparison of two rows of finished suites over the same rooms and seeds: run k of a room is seeded
`seed + k` in both, so the two rows met the same start orientations and the per-run ratio is a paired figure."""

from __future__ import annotations

import json
import math
from pathlib import Path

import numpy as np

from cleannav.statistics import finite_or_none, room_bootstrap

PAIRED_FIELDS = ("steps", "finished", "bumps")
"""What a paired comparison reads of each run, and what a suite's digest keeps of each (`paired_runs_of`)."""


def suite_rows(source: Path, label: str) -> tuple[dict[str, dict], int]:
    """Every room's rows of a finished suite and its first seed, from the suite's folder (`rooms/<room>/results.json`,
    in summary.json's order) or from its digest (`results/digests/suites/<name>.json`, whose `runs` keep each run's
    `PAIRED_FIELDS`: a suite whose folder is gone still pairs); errors name `label` and the file."""
    if source.suffix == ".json":
        return _digest_rows(source, label)
    try:
        summary = json.loads((source / "summary.json").read_text())
        rooms = {room: json.loads((source / "rooms" / room / "results.json").read_text()) for room in summary["worlds"]}
        stamp = json.loads((source / "rooms" / summary["worlds"][0] / "suite_settings.json").read_text())
    except (OSError, ValueError, KeyError, IndexError, TypeError) as err:
        raise ValueError(
            f"{label}: {source} is not a finished suite (summary.json and its rooms' files: {err})"
        ) from err
    return rooms, int(stamp.get("seed", 0))


def _digest_rows(digest: Path, label: str) -> tuple[dict[str, dict], int]:
    """`suite_rows` of a suite's digest: its `runs` as rooms' rows, and its settings' seed."""
    try:
        kept = json.loads(digest.read_text())
        runs, seed = kept["runs"], int(kept["settings"].get("seed", 0))
    except (OSError, ValueError, TypeError, AttributeError) as err:
        raise ValueError(f"{label}: {digest}: not a readable suite digest ({err})") from err
    except KeyError as err:
        raise ValueError(
            f"{label}: {digest}: no field {err} (a digest written before digests kept each run; compare the suite's "
            f"folder, or run it again)"
        ) from None
    return {room: {policy: {"runs": r} for policy, r in rows.items()} for room, rows in runs.items()}, seed


def paired_runs_of(rooms: dict[str, dict]) -> dict[str, dict[str, list[dict]]]:
    """Of each room's rows (`suite_rows`), each policy's runs reduced to `PAIRED_FIELDS`: what a digest keeps."""
    return {
        room: {policy: [{k: run[k] for k in PAIRED_FIELDS} for run in row["runs"]] for policy, row in rows.items()}
        for room, rows in rooms.items()
    }


def run_steps(run: dict) -> float:
    """A run's steps, infinite when it did not finish (as the suite's median counts it)."""
    return float(run["steps"]) if run["finished"] else math.inf


def step_ratio(a: dict, b: dict) -> float:
    """Run a's steps over run b's; 1 where neither finished (a tie), infinite or 0 where one of them did not."""
    sa, sb = run_steps(a), run_steps(b)
    return 1.0 if math.isinf(sa) and math.isinf(sb) else sa / sb


def paired_runs(rooms_a: dict, row_a: str, rooms_b: dict, row_b: str) -> dict[str, list[tuple[dict, dict]]]:
    """Per shared room, the runs of `row_a` and `row_b` paired by their index (the same seed)."""
    pairs = {}
    for room, results in rooms_a.items():
        if row_a in results and room in rooms_b and row_b in rooms_b[room]:
            pairs[room] = list(zip(results[row_a]["runs"], rooms_b[room][row_b]["runs"]))
    return {room: runs for room, runs in pairs.items() if runs}


def compare_rows(rooms_a: dict, row_a: str, rooms_b: dict, row_b: str, seed: int = 0) -> dict:
    """Row a against row b over their shared rooms and seeds:
    - steps: the median of the per-run ratio a / b (`step_ratio`) with its 95 % bootstrap interval over rooms, and
      the rooms where each row is better (the room's median ratio below or above 1; equal: a tie);
    - bump events: the median of the per-run difference a - b with its interval, and the rooms where each row has
      fewer (its mean over the room's runs). A difference, not a ratio: runs of 0 bump events are common.
    `seed` seeds the bootstrap."""
    pairs = paired_runs(rooms_a, row_a, rooms_b, row_b)
    if not pairs:
        raise ValueError(f"a, b: {row_a!r} and {row_b!r} share no rooms (each row must be in a room of both suites)")
    ratios = [[step_ratio(a, b) for a, b in runs] for runs in pairs.values()]
    bumps = [[float(a["bumps"] - b["bumps"]) for a, b in runs] for runs in pairs.values()]
    room_ratio = [float(np.median(r)) for r in ratios]
    room_bumps = [float(np.mean(d)) for d in bumps]
    return {
        "a": row_a,
        "b": row_b,
        "rooms": list(pairs),
        "runs": sum(len(runs) for runs in pairs.values()),
        "steps": {
            "median_ratio": finite_or_none(float(np.median(sum(ratios, [])))),
            "interval": [finite_or_none(x) for x in room_bootstrap(ratios, np.median, seed)],
            "rooms_a_better": sum(r < 1 for r in room_ratio),
            "rooms_b_better": sum(r > 1 for r in room_ratio),
            "rooms_tied": sum(r == 1 for r in room_ratio),
        },
        "bumps": {
            "median_difference": float(np.median(sum(bumps, []))),
            "interval": list(room_bootstrap(bumps, np.median, seed)),
            "rooms_a_fewer": sum(d < 0 for d in room_bumps),
            "rooms_b_fewer": sum(d > 0 for d in room_bumps),
            "rooms_tied": sum(d == 0 for d in room_bumps),
        },
    }


def compare_markdown(result: dict) -> str:
    """The comparison as a Markdown table."""
    s, b = result["steps"], result["bumps"]
    ratio = "inf" if s["median_ratio"] is None else f"{s['median_ratio']:.2f}"  # None: a's median run did not finish
    ends = ", ".join("inf" if x is None else f"{x:.2f}" for x in s["interval"])
    a_name, b_name = result["a"], result["b"]
    return (
        f"**{a_name}** against **{b_name}**: {len(result['rooms'])} rooms, {result['runs']} paired runs "
        f"(the same seeds); [95 % bootstrap interval over rooms].\n\n"
        "| figure | median | rooms a better | rooms b better | ties |\n|---|---|---|---|---|\n"
        f"| steps a / b (per run) | {ratio} [{ends}] | {s['rooms_a_better']} | {s['rooms_b_better']} | "
        f"{s['rooms_tied']} |\n"
        f"| bump events a - b (per run) | {b['median_difference']:g} [{b['interval'][0]:g}, {b['interval'][1]:g}] | "
        f"{b['rooms_a_fewer']} | {b['rooms_b_fewer']} | {b['rooms_tied']} |\n"
    )
