"""Tables as Markdown: Table II's columns for evaluated policies, the paper's own Table II, the FCRNO2
ablation's test metrics, and the unseen-room benchmark's policies."""

from __future__ import annotations

from cleannav.measures import format_steps, table_measures

PAPER_TABLE_II = {
    "random": (8410, 211, "28m 35s"),
    "table1_2": (9891, 190, "29m 24s"),
    "table1_3": (15245, 293, "49m 26s"),
    "table1_4": (32533, 615, "1h 42m 52s"),
    "table1_5": (14685, 461, "44m 37s"),
    "table1_6": ("did not finish (circled for hours, Section IV-G)", None, None),
    "table1_7": (66768, 455, "3h 01m 15s"),
    "table1_8": (12085, 160, "29m 31s"),
}
"""The paper's Table II (avg. steps, bumps, test time; #6 never finished, its bumps and time omitted)."""


BUMP_DEFINITION = (
    "Bumps: ours are bump events, the first step of each contact with a wall or an obstacle (a "
    'bumper press), as the paper\'s "about 32 steps between bumps" of its random robot reads; the '
    "steps spent pressed against something are `contact_steps` in results.json."
)


def table(results: dict[str, dict]) -> str:
    """Table II's columns (layout and k_a as the paper's), the contact model, how many runs finished or got stuck,
    then every measure's average that has a column (`cleannav.measures.table_measures`: steps to visit
    all dirt, bump events, contact steps, simulated testing time, dirt visited, wall time); a row without a contact
    model ran with `stop`, and one without a measure shows the measure's `missing`."""
    headings = ["#", "policy", "layout", "k_a", "contact", "finished", "stuck", *(m.heading for m in table_measures())]
    lines = ["| " + " | ".join(headings) + " |", "|---" * len(headings) + "|"]
    for i, (name, result) in enumerate(results.items(), 1):
        a = result["averages"]
        cells = [
            str(i),
            name,
            f"{result.get('layout', '-')}",
            f"{result.get('k_a', '-')}",
            result.get("contact", "stop"),
            f"{a['finished']}/{a['runs']}",
            f"{a.get('stuck', 0)}",
        ]
        cells += [m.cell(a.get(m.key, m.missing), result) for m in table_measures()]
        lines.append("| " + " | ".join(cells) + " |")
    return "\n".join(lines) + "\n"


def paper_table(results: dict[str, dict], paper_rows: dict[str, str] | None = None) -> str:
    """Our averages beside the paper's Table II, row by row, with the bump definition stated: the paper's row of
    the same name, or the one `paper_rows` names for it (e.g. a run folder `t1_3_s0` -> `table1_3`)."""
    lines = [
        BUMP_DEFINITION,
        "",
        "| policy | paper avg. steps | paper avg. bumps | paper test time | ours finished "
        "| ours avg. steps (finished runs) | ours avg. bumps |",
        "|---|---|---|---|---|---|---|",
    ]
    for name, result in results.items():
        steps, bumps, time_ = PAPER_TABLE_II.get((paper_rows or {}).get(name, name), (None, None, None))
        a = result["averages"]
        lines.append(
            f"| {name} | {steps if steps else '-'} | {bumps if bumps else '-'} | {time_ or '-'} | "
            f"{a['finished']}/{a['runs']} | {format_steps(a['steps'])} | {a['bumps']:,.0f} |"
        )
    return "\n".join(lines) + "\n"


ABLATION_COLUMNS = [
    "depth/abs_rel",
    "depth/rmse",
    "depth/delta1",
    "depth/delta2",
    "depth/delta3",
    "dirt/precision",
    "dirt/recall",
    "dirt/f1",
    "dirt/iou",
    "dirt/spot_recall",
    "dirt/spot_fp_rate",
]
"""The test metrics of the FCRNO2 ablation's table (a single-task variant has its task's only)."""


def ablation_table(results: dict[str, dict]) -> str:
    """Every FCRNO2 variant's test metrics, one row each; "-" where a variant has no such output."""
    columns = [*ABLATION_COLUMNS, "epochs", "training minutes"]
    lines = ["| variant | " + " | ".join(columns) + " |", "|---" * (len(columns) + 1) + "|"]
    for name, result in results.items():
        cells = [f"{result['test'][c]:.3f}" if c in result["test"] else "-" for c in ABLATION_COLUMNS]
        cells += [
            f"{result['epochs']}" if "epochs" in result else "-",
            f"{result['train_minutes']:.1f}" if "train_minutes" in result else "-",
        ]
        lines.append(f"| {name} | " + " | ".join(cells) + " |")
    return "\n".join(lines) + "\n"


def suite_table(rows: dict[str, dict]) -> str:
    """A suite's policies side by side (finished fraction, median steps / oracle, median bump events a run, each
    with its 95 % interval over rooms where the suites have them, and who drove where they recorded it) and, for a
    suite with the shipped test world, each one's runs there (finished, mean steps of the finished runs)."""
    intervals = any("finished_interval" in row for row in rows.values())
    shares = any(row.get("who_drove") for row in rows.values())
    tested = any(row.get("test_world") for row in rows.values())
    mark = " [95 %]" if intervals else ""
    headings = [
        "policy",
        "contact",
        f"finished{mark}",
        f"median steps / oracle{mark}",
        f"median bump events a run{mark}",
        *(["who drove"] if shares else []),
        *(["test world: finished", "test world: avg. steps (finished runs)"] if tested else []),
    ]
    lines = ["| " + " | ".join(headings) + " |", "|---" * len(headings) + "|"]
    for name, row in rows.items():
        test = row.get("test_world")
        finished = f"{row['finished_fraction']:.0%}" + _bracket(row.get("finished_interval"), "{:.0%}")
        ratio = _ratio(row["median_steps_over_oracle"]) + _bracket(row.get("median_steps_over_oracle_interval"))
        bumps = f"{row['median_bumps']:g}" + _bracket(row.get("median_bumps_interval"), "{:g}")
        cells = [name, row["contact"], f"{finished} of {row['runs']}", ratio, bumps]
        cells += [shares_cell(row.get("who_drove"))] if shares else []
        if tested:
            done = f"{test['outcomes'].count('finished')}/{len(test['outcomes'])}" if test else "-"
            cells += [done, format_steps(test["steps"]) if test else "-"]
        lines.append("| " + " | ".join(cells) + " |")
    return "\n".join(lines) + "\n"


def _ratio(value: float | None) -> str:
    return f"{value:.2f}" if value is not None else "did not finish"


def _bracket(interval: list | None, fmt: str | None = None) -> str:
    """ " [low, high]" of an interval (an infinite end: inf), or nothing for a suite without one."""
    if not interval:
        return ""
    ends = [
        ("inf" if x is None else fmt.format(x)) if fmt else (_ratio(x) if x is not None else "inf") for x in interval
    ]
    return f" [{ends[0]}, {ends[1]}]"


def shares_cell(shares: dict | None) -> str:
    """Who drove, largest share first, shares under half a percent left out; "-" for a suite without them."""
    ranked = sorted((shares or {}).items(), key=lambda item: -item[1])
    return ", ".join(f"{part} {share:.0%}" for part, share in ranked if share >= 0.005) or "-"
