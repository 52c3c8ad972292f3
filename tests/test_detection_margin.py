"""benchmarks/detection_margin.py: which collisions it counts, and its per-collision
figures against the scenario's own geometry."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / "benchmarks"))

from detection_margin import is_moving  # noqa: E402


def test_a_group_of_robots_counts_by_its_numbered_names():
    assert is_moving("obstacle2", ["obstacle"])  # count: 2, name obstacle
    assert is_moving("crosser", ["crosser"])
    assert not is_moving("cylinder3", ["obstacle"])
    assert not is_moving("", ["obstacle"])
    assert not is_moving("wall", ["obstacle"])


def test_head_on_collisions_are_ahead_and_the_obstacle_closes_at_most_at_its_speed():
    """The baseline meets head_on.yaml's robot (0.05 m/s, straight west at the robot's
    line) in every trial: each listed collision is within 45° of the heading, seen by the
    IR first, and the obstacle's closing speed is positive and at most its own speed."""
    out = subprocess.run([sys.executable, str(ROOT / "benchmarks/detection_margin.py"), "--arm", "baseline",
                          "--episodes", "3", "--scenarios", "head_on", "--compare-seeds", "--detail"],
                         capture_output=True, text=True, timeout=600)
    assert out.returncode == 0, out.stderr
    rows = [line.split() for line in out.stdout.splitlines() if line.startswith("head_on ") and "m/s" in line]
    assert len(rows) == 3
    for row in rows:
        margin, seen, bearing, other = float(row[2]), row[4], float(row[5].rstrip("°")), float(row[8])
        assert 0 < margin < 2.0
        assert seen == "yes"
        assert abs(bearing) <= 45
        assert 0 < other <= 0.05 + 1e-6
