"""Tables as Markdown: Table II's columns for evaluated policies, and the paper's own Table II."""

from __future__ import annotations

PAPER_TABLE_II = {
    "random": (8410, 211, "28m 35s"), "table1_2": (9891, 190, "29m 24s"), "table1_3": (15245, 293, "49m 26s"),
    "table1_4": (32533, 615, "1h 42m 52s"), "table1_5": (14685, 461, "44m 37s"), "table1_6": (None, None, None),
    "table1_7": (66768, 455, "3h 01m 15s"), "table1_8": (12085, 160, "29m 31s"),
}
"""The paper's Table II (avg. steps, bumps, test time; #6 never finished)."""


def format_steps(steps: float | None) -> str:
    """Average steps to visit all dirt, or "did not finish" when no run did."""
    return f"{steps:,.0f}" if steps is not None else "did not finish"


def format_time(seconds: float | None) -> str:
    """A simulated duration as the paper writes it ("1h 42m 52s", "28m 35s"); "-" when unknown."""
    if seconds is None:
        return "-"
    h, rest = divmod(int(round(seconds)), 3600)
    return f"{h}h {rest // 60:02d}m {rest % 60:02d}s" if h else f"{rest // 60}m {rest % 60:02d}s"


def table(results: dict[str, dict]) -> str:
    """Table II's columns: steps to visit all dirt, bumps, simulated testing time (averages)."""
    lines = ["| # | policy | finished | Avg. steps | Avg. bumps | Avg. testing time (simulated) | Avg. dirt visited "
             "| Avg. wall time |", "|---|---|---|---|---|---|---|---|"]
    for i, (name, result) in enumerate(results.items(), 1):
        a = result["averages"]
        steps = format_steps(a["steps"])
        lines.append(f"| {i} | {name} | {a['finished']}/{a['runs']} | {steps} | {a['bumps']:,.0f} | "
                     f"{format_time(a['sim_seconds'])} | {a['dirt_visited']:.1f} / {result['runs'][0]['dirt_total']} | "
                     f"{a['wall_seconds']:.1f} s |")
    return "\n".join(lines) + "\n"


def paper_table(results: dict[str, dict]) -> str:
    """Our averages beside the paper's Table II, row by row."""
    lines = ["| policy | paper avg. steps | paper avg. bumps | paper test time | ours avg. steps | ours avg. bumps |",
             "|---|---|---|---|---|---|"]
    for name, result in results.items():
        steps, bumps, time_ = PAPER_TABLE_II.get(name, (None, None, None))
        a = result["averages"]
        lines.append(f"| {name} | {steps if steps else '-'} | {bumps if bumps else '-'} | {time_ or '-'} | "
                     f"{format_steps(a['steps'])} | {a['bumps']:,.0f} |")
    return "\n".join(lines) + "\n"
