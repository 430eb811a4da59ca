"""Bootstrap intervals over rooms and the paired comparison of two rows, against hand computations."""

from __future__ import annotations

import math

import numpy as np
import pytest

from cleannav.evaluation.compare import compare_markdown, compare_rows, step_ratio
from cleannav.statistics import room_bootstrap


def test_the_finished_fractions_interval_over_three_rooms_is_the_hand_computed_percentiles():
    """Rooms finished 3/3, 3/3 and 2/3. A resample of three rooms that draws the third k times pools to
    (9 - k) / 9: k = 3 (pooled 2/3) has chance 1/27 = 3.7 % and k = 0 (pooled 1) 8/27, each more than the 2.5 % tail,
    so the 95 % percentile interval is [2/3, 1]."""
    low, high = room_bootstrap([[1, 1, 1], [1, 1, 1], [1, 1, 0]], np.mean)
    assert low == pytest.approx(2 / 3) and high == 1.0


def test_two_rooms_that_disagree_span_the_whole_range_and_one_room_gives_its_own_value():
    """Rooms 1 and 0: resamples AA, AB, BA, BB pool to 1, 0.5, 0.5, 0 with chances 1/4, 1/2, 1/4."""
    assert room_bootstrap([[1.0], [0.0]], np.mean) == (0.0, 1.0)
    assert room_bootstrap([[2.0, 4.0]], np.median) == (3.0, 3.0)
    with pytest.raises(ValueError, match="rooms: a bootstrap over rooms needs at least one room"):
        room_bootstrap([], np.mean)
    with pytest.raises(ValueError, match="statistic: a room bootstrap takes np.mean or np.median"):
        room_bootstrap([[1.0], [0.0]], np.max)


def test_rooms_of_different_run_counts_pool_every_run_once():
    """Rooms [1, 1, 1] and [0]: the resamples AA, AB, BA, BB pool to 1, 3/4, 3/4 and 0 (the padding counts for
    nothing), with chances 1/4, 1/2, 1/4, so the 95 % interval is [0, 1] and a 40 % one's ends are both 3/4."""
    assert room_bootstrap([[1.0, 1.0, 1.0], [0.0]], np.mean) == (0.0, 1.0)
    assert room_bootstrap([[1.0, 1.0, 1.0], [0.0]], np.mean, level=0.4) == (0.75, 0.75)


def test_a_median_on_runs_that_did_not_finish_has_an_infinite_end():
    low, high = room_bootstrap([[1.0, math.inf], [math.inf, math.inf], [1.0, 1.0]], np.median)
    assert low == 1.0 and high == math.inf


def _run(steps, bumps=0, finished=True):
    return {"steps": steps, "bumps": bumps, "finished": finished}


def test_step_ratios_count_a_run_that_did_not_finish_as_infinitely_long():
    assert step_ratio(_run(100), _run(200)) == 0.5
    assert step_ratio(_run(100), _run(9, finished=False)) == 0.0
    assert step_ratio(_run(9, finished=False), _run(100)) == math.inf
    assert step_ratio(_run(9, finished=False), _run(7, finished=False)) == 1.0  # neither: a tie


def test_a_paired_comparison_reports_the_median_ratio_the_rooms_each_wins_and_the_bump_difference():
    a = {
        "r1": {"x": {"runs": [_run(100, 1), _run(300, 0)]}},
        "r2": {"x": {"runs": [_run(200, 2), _run(200, 2)]}},
        "r3": {"x": {"runs": [_run(400, 0), _run(400, 5)]}},
        "r4": {"x": {"runs": [_run(50)]}},  # not in b: left out
    }
    b = {
        "r1": {"y": {"runs": [_run(200, 1), _run(300, 1)]}},
        "r2": {"y": {"runs": [_run(100, 0), _run(100, 0)]}},
        "r3": {"y": {"runs": [_run(400, 1), _run(400, 1)]}},
    }
    result = compare_rows(a, "x", b, "y")
    # ratios per run: r1 0.5, 1; r2 2, 2; r3 1, 1 -> pooled median of [0.5, 1, 2, 2, 1, 1] is 1; room medians
    # 0.75 (x better), 2 (y better), 1 (a tie)
    assert result["rooms"] == ["r1", "r2", "r3"] and result["runs"] == 6
    steps = result["steps"]
    assert steps["median_ratio"] == 1.0
    assert (steps["rooms_a_better"], steps["rooms_b_better"], steps["rooms_tied"]) == (1, 1, 1)
    assert steps["interval"][0] <= 1.0 <= steps["interval"][1]
    # bump differences: r1 0, -1; r2 2, 2; r3 -1, 4 -> median of [0, -1, 2, 2, -1, 4] is 1; room means -0.5, 2, 1.5
    bumps = result["bumps"]
    assert bumps["median_difference"] == 1.0
    assert (bumps["rooms_a_fewer"], bumps["rooms_b_fewer"], bumps["rooms_tied"]) == (1, 2, 0)
    assert "| steps a / b (per run) | 1.00 [" in compare_markdown(result)


def test_a_row_whose_median_run_did_not_finish_reads_as_infinitely_many_times_the_others_steps():
    a = {room: {"x": {"runs": [_run(10_000, finished=False)] * 2}} for room in ("r1", "r2")}
    b = {room: {"y": {"runs": [_run(500), _run(600)]}} for room in ("r1", "r2")}
    result = compare_rows(a, "x", b, "y")
    assert result["steps"]["median_ratio"] is None and result["steps"]["rooms_b_better"] == 2
    assert "| steps a / b (per run) | inf [inf, inf] | 0 | 2 | 0 |" in compare_markdown(result)


def test_rows_that_share_no_room_are_refused_naming_both():
    a = {"r1": {"x": {"runs": [_run(100)]}}}
    b = {"r2": {"y": {"runs": [_run(100)]}}}
    with pytest.raises(ValueError, match=r"a, b: 'x' and 'y' share no rooms"):
        compare_rows(a, "x", b, "y")
    with pytest.raises(ValueError, match=r"a, b: 'x' and 'z' share no rooms"):
        compare_rows(a, "x", {"r1": {"y": {"runs": [_run(1)]}}}, "z")
