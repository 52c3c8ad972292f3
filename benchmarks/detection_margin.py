"""Time from first sight to contact, against the time a manoeuvre takes: why some
moving-obstacle collisions are out of reach of any inference from these sensors.

For every episode of an arm that ends in a collision with a moving robot, the ground
truth (``bayesarb_khepera.truth``) gives the first tick at which that robot came near
enough for a facing IR sensor to read above the presence threshold (about 36 mm) and the
tick of contact. Printed per scenario: collisions, and the median and 90th percentile of
the time from first sight to contact, beside

* the time the robot needs to turn 90° on the spot (the paper's turns: wheels at ±50 %
  of full speed, so ω = 2 · 0.5 · v_max / wheel distance);
* the time it needs to drive its own diameter plus the obstacle's (0.14 m) at full
  speed — to clear a crossing obstacle's path.

With ``--detail``, one line per such collision: its seed, the time from first sight to
contact, whether an IR sensor of the robot read above the presence threshold in that
time (a robot closing in between two sensors' axes can be near and unseen), the
obstacle's bearing from the heading at contact (0° ahead, ±180° behind), the robot's
and the obstacle's speed along the line between them over the last second (positive:
toward the other), and what the robot was doing in the last second.

Run: ``.venv/bin/python benchmarks/detection_margin.py [--episodes N] [--arm NAME]
[--scenarios paper,crossing] [--compare-seeds] [--detail]``; ``--compare-seeds`` runs the
trials ``bayesarb compare SCENARIO --trials N`` runs (the scenario's seed through
:func:`bayesarb.experiment.trial_seeds`), so the collisions are those of its table.
"""

from __future__ import annotations

import argparse
import math
import sys
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
SCENARIOS = ("crossing", "head_on", "head_on_slow", "same_direction_left", "same_direction_right", "paper")


def main() -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--episodes", type=int, default=40)
    p.add_argument("--arm", default="baseline")
    p.add_argument("--seed", type=int, default=0, help="offset added to each scenario's seed")
    p.add_argument("--scenarios", default=",".join(SCENARIOS), help="comma-separated names under scenarios/")
    p.add_argument("--compare-seeds", action="store_true",
                   help="the seeds `bayesarb compare --trials N` uses (N = --episodes)")
    p.add_argument("--detail", action="store_true", help="one line per collision")
    args = p.parse_args()
    from bayesarb.experiment import trial_seeds
    from bayesarb.arms import build_arm
    from bayesarb.plugins import get_host
    from bayesarb.scenario import load_scenario
    from bayesarb_khepera.motion_perception import ir_distance

    host = get_host()
    how = "bayesarb compare's trial seeds" if args.compare_seeds else f"seeds = scenario seed + {args.seed} + k"
    print(f"arm {args.arm}, {args.episodes} episodes per scenario, {how}")
    print(f"{'scenario':<22}{'collisions':>11}{'sight->contact median':>23}{'p90':>7}{'min':>7}"
          f"{'turn 90°':>10}{'clear 0.14 m':>14}")
    details = []
    for name in args.scenarios.split(","):
        s = load_scenario(ROOT / "scenarios" / f"{name}.yaml")
        ctrl = build_arm(s, args.arm, host)
        threshold = float((s.controller.perception_params or {}).get("presence_threshold", 100.0))
        seeing = float(ir_distance(threshold))
        margins = []
        seeds = trial_seeds(int(s.seed) + args.seed, args.episodes) if args.compare_seeds else \
            [int(s.seed) + args.seed + k for k in range(args.episodes)]
        for seed in seeds:
            r = ctrl.run(seed, trace=True, truth=True)
            hit = str(r.summary["collided_with"] or "").removeprefix("robot:")
            if r.summary["outcome"] != "collision" or not is_moving(hit, [m.name for m in s.moving_obstacles]):
                continue
            first, first_row = None, 0
            for i, row in enumerate(r.trace):
                m = (row.get("truth") or {}).get("moving")
                if m is not None and m["name"] == hit and m["distance"] < seeing:
                    if first is None:
                        first, first_row = row["time"], i
                elif first is not None and (m is None or m["distance"] >= seeing):
                    first = None  # lost again: the sighting that ends in contact starts later
            contact = r.trace[-1]["time"]
            if first is not None:
                margins.append(contact - first)
                if args.detail:
                    seen = any(max(row["readings"]["ir"]) > threshold for row in r.trace[first_row:])
                    details.append((name, seed, contact - first, seen, *_contact(r.trace, s, hit)))
        vmax = s.robot.max_speed
        axle = float(s.robot.wheel_distance)
        turn = (math.pi / 2) / (2 * 0.5 * vmax / axle)
        clear = 0.14 / vmax
        if margins:
            print(f"{name:<22}{len(margins):>11}{np.median(margins):>21.2f} s{np.percentile(margins, 90):>6.2f}s"
                  f"{min(margins):>6.2f}s{turn:>9.2f}s{clear:>13.2f}s")
        else:
            print(f"{name:<22}{0:>11}{'-':>23}{'-':>7}{'-':>7}{turn:>9.2f}s{clear:>13.2f}s")
    if args.detail:
        print(f"\n{'scenario':<22}{'seed':>11}{'sight->contact':>16}{'IR saw it':>10}{'bearing':>9}"
              f"{'robot closing':>15}{'obstacle closing':>18}  last second")
        for name, seed, margin, seen, bearing, own, other, last in details:
            print(f"{name:<22}{seed:>11}{margin:>14.2f} s{'yes' if seen else 'no':>10}{bearing:>8.0f}°"
                  f"{own:>11.3f} m/s{other:>14.3f} m/s  {last}")
    return 0


def is_moving(body: str, names: list[str]) -> bool:
    """Whether ``body`` (a collision's other body) is one of the scenario's moving robots
    ``names``: a robot named there, or one of a group of ``count`` robots named
    ``obstacle``, which the world calls obstacle1, obstacle2, ..."""
    return bool(body) and bool({body, body.rstrip("0123456789")} & set(names))


def _contact(trace: list, scenario, hit: str) -> tuple[float, float, float, str]:
    """At the last tick: the obstacle's bearing from the robot's heading (degrees), the
    robot's and the obstacle's mean velocity along the line between them, toward the
    other, over the last second (m/s, from the poses 10 ticks apart), and the behaviors
    of the last 10 ticks."""
    a, b = trace[max(0, len(trace) - 11)], trace[-1]
    dt = float(b["time"] - a["time"]) or float(scenario.control_step)
    (x0, y0, _), (x1, y1, h1) = a["pose"][:3], b["pose"][:3]
    (ox0, oy0), (ox1, oy1) = a["obstacles"][hit][:2], b["obstacles"][hit][:2]
    dx, dy = ox1 - x1, oy1 - y1
    d = math.hypot(dx, dy) or 1.0
    ux, uy = dx / d, dy / d
    own = ((x1 - x0) * ux + (y1 - y0) * uy) / dt
    other = -((ox1 - ox0) * ux + (oy1 - oy0) * uy) / dt
    bearing = math.degrees(math.atan2(dy, dx) - h1)
    bearing = (bearing + 180.0) % 360.0 - 180.0
    last = ",".join(dict.fromkeys(str(r["selected"]) for r in trace[-10:]))
    return bearing, own, other, last


if __name__ == "__main__":
    sys.exit(main())
