"""Checking a scenario's ``expect:`` block against results.

Used by ``bayesarb run`` (the single-run expectations) and by the pytest plugin
(all of them, including success rates over many seeded trials).
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any

from .scenario import Scenario

__all__ = ["single_run_failures"]


def single_run_failures(scenario: Scenario, summary: Mapping[str, Any]) -> list[str]:
    """What a single run's summary fails of the scenario's expectations (``[]`` = none).

    Only checked when the expectations apply to the run: the same arm, and (when the
    block lists ``seeds``) a seed among them.
    """
    e = scenario.expect
    if e is None or summary.get("arm", "proposed") != e.arm:
        return []
    if e.seeds is not None and summary.get("seed") not in e.seeds:
        return []
    out: list[str] = []
    if e.outcome is not None and summary["outcome"] != e.outcome:
        out.append(f"outcome {summary['outcome']!r}, expected {e.outcome!r}")
    if e.max_time_to_goal_s is not None and summary["outcome"] == "success" and summary["time_s"] > e.max_time_to_goal_s:
        out.append(f"time to goal {summary['time_s']:.1f} s, expected at most {e.max_time_to_goal_s} s")
    if e.max_collisions is not None and e.max_collisions == 0 and summary["outcome"] == "collision":
        out.append(f"a collision (with {summary.get('collided_with')}), expected none")
    seen = summary.get("behaviors", {})
    for b in e.behaviors_present:
        if not seen.get(b):
            out.append(f"behavior {b!r} never ran, expected it to")
    for b in e.behaviors_absent:
        if seen.get(b):
            out.append(f"behavior {b!r} ran {seen[b]} ticks, expected it never to")
    return out
