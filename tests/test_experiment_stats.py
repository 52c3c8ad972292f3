"""Statistics of ``bayesarb.experiment`` against hand-computed values and brute force."""

from __future__ import annotations

import math

import pytest
from hypothesis import given
from hypothesis import strategies as st

from bayesarb.experiment import (
    arm_statistics,
    collision_category,
    fisher_exact_p,
    wilson_interval,
)


def test_wilson_31_of_60_by_hand() -> None:
    # p̂ = 31/60 = 0.516667, z = 1.959964, z² = 3.841459, z²/n = 0.064024
    # centre = (0.516667 + 0.032012) / 1.064024 = 0.515664
    # half   = 1.959964 / 1.064024 * sqrt(0.516667*0.483333/60 + 3.841459/14400)
    #        = 1.842028 * sqrt(0.0041620 + 0.00026677) = 1.842028 * 0.066549 = 0.122586
    lo, hi = wilson_interval(31, 60)
    assert lo == pytest.approx(0.393078, abs=2e-6)
    assert hi == pytest.approx(0.638250, abs=2e-6)


def test_wilson_54_of_60_by_hand() -> None:
    # p̂ = 0.9; centre = (0.9 + 0.032012) / 1.064024 = 0.875931
    # half = 1.842028 * sqrt(0.9*0.1/60 + 0.00026677) = 1.842028 * sqrt(0.00176677) = 0.077426
    lo, hi = wilson_interval(54, 60)
    assert lo == pytest.approx(0.798505, abs=2e-6)
    assert hi == pytest.approx(0.953357, abs=2e-6)


def test_wilson_edges() -> None:
    # k = 0: the interval is [0, z²/(n+z²)]; k = n mirrors it
    lo, hi = wilson_interval(0, 10)
    assert lo == 0.0 and hi == pytest.approx(3.841459 / 13.841459, abs=1e-6)
    lo, hi = wilson_interval(10, 10)
    assert hi == 1.0 and lo == pytest.approx(10 / 13.841459, abs=1e-6)
    assert wilson_interval(0, 0) == (0.0, 1.0)
    with pytest.raises(ValueError):
        wilson_interval(5, 4)


@given(st.integers(1, 500).flatmap(lambda n: st.tuples(st.integers(0, n), st.just(n))))
def test_wilson_endpoints_solve_the_score_equation(kn: tuple[int, int]) -> None:
    # the Wilson interval is {p : (p̂ − p)² ≤ z² p(1 − p)/n}: its ends are the roots
    k, n = kn
    z = 1.959963984540054
    ph = k / n
    lo, hi = wilson_interval(k, n)
    assert 0.0 <= lo <= ph <= hi <= 1.0
    for p in (lo, hi):
        if 0.0 < p < 1.0:
            assert (ph - p) ** 2 == pytest.approx(z * z * p * (1 - p) / n, rel=1e-6, abs=1e-12)


def _fisher_brute(a: int, b: int, c: int, d: int) -> float:
    """Two-sided Fisher p by enumerating every table with the same margins."""
    r1, r2, c1 = a + b, c + d, a + c
    n = r1 + r2

    def prob(x: int) -> float:
        return math.comb(r1, x) * math.comb(r2, c1 - x) / math.comb(n, c1)

    observed = prob(a)
    lo, hi = max(0, c1 - r2), min(r1, c1)
    return min(1.0, sum(prob(x) for x in range(lo, hi + 1) if prob(x) <= observed * (1 + 1e-7)))


def test_fisher_small_table_by_hand() -> None:
    # [[3, 1], [1, 3]]: margins 4/4, 4/4; P(a) = C(4,a) C(4,4−a) / C(8,4) = (1, 16, 36, 16, 1)/70.
    # Observed a = 3 (16/70); tables no more likely: a = 0, 1, 3, 4 -> 34/70.
    assert fisher_exact_p(3, 4, 1, 4) == pytest.approx(34 / 70, rel=1e-9)
    # [[5, 0], [0, 5]]: P(a=5) = 1/252; two-sided doubles it
    assert fisher_exact_p(5, 5, 0, 5) == pytest.approx(2 / 252, rel=1e-9)
    # the paper's 31/60 against 54/60 is strongly significant
    assert fisher_exact_p(31, 60, 54, 60) < 1e-4


@given(st.integers(0, 12), st.integers(1, 12), st.integers(0, 12), st.integers(1, 12))
def test_fisher_matches_enumeration(k1: int, n1: int, k2: int, n2: int) -> None:
    k1, k2 = min(k1, n1), min(k2, n2)
    assert fisher_exact_p(k1, n1, k2, n2) == pytest.approx(_fisher_brute(k1, n1 - k1, k2, n2 - k2), rel=1e-6)


def test_collision_categories() -> None:
    assert collision_category("wall:north") == "walls"
    assert collision_category("cylinder:2") == "cylinders"
    assert collision_category("robot:obstacle1") == "moving_robots"
    assert collision_category("mystery") == "other"
    # the kinematic world's names: cylinders by layout name, obstacles by scenario name
    assert collision_category("cylinder0") == "cylinders"
    assert collision_category("wall:inner1") == "walls"
    assert collision_category("obstacle2", moving=["obstacle1", "obstacle2"]) == "moving_robots"
    assert collision_category("obstacle2") == "other"
    assert collision_category(None) == "other"


def _summary(outcome: str, time_s: float = 10.0, path: float = 1.0, hit: str | None = None) -> dict:
    return {"outcome": outcome, "time_s": time_s, "path_length_m": path, "collided_with": hit,
            "min_clearance_m": 0.1, "avoidances": 2, "behaviors": {"go_straight": 3}}


def test_arm_statistics_counts_and_means() -> None:
    rows = ([_summary("success", 10.0, 1.0)] * 3 + [_summary("success", 20.0, 2.0)]
            + [_summary("collision", 5.0, 0.5, "robot:obstacle1")] * 2
            + [_summary("collision", 5.0, 0.5, "wall:east")] + [_summary("timeout", 60.0, 3.0)])
    a = arm_statistics(rows)
    assert (a["trials"], a["successes"], a["collisions"], a["timeouts"]) == (8, 4, 3, 1)
    assert a["success_rate"] == 0.5 and a["collision_rate"] == 0.375 and a["timeout_rate"] == 0.125
    assert a["ci95"] == [round(v, 6) for v in wilson_interval(4, 8)]
    assert a["mean_time_to_goal_s"] == pytest.approx(12.5)  # successes only: (3*10 + 20) / 4
    assert a["mean_path_length_m"] == pytest.approx((3 + 2 + 1.5 + 3) / 8)
    assert a["collisions_by"] == {"walls": 1, "cylinders": 0, "moving_robots": 2, "other": 0}
    assert a["behavior_ticks"] == {"go_straight": 24}


def test_arm_statistics_without_successes() -> None:
    a = arm_statistics([_summary("timeout")] * 3)
    assert a["mean_time_to_goal_s"] is None and a["success_rate"] == 0.0
