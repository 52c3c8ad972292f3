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

Run: ``.venv/bin/python benchmarks/detection_margin.py [--episodes N] [--arm NAME]``.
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
    args = p.parse_args()
    from bayesarb.arms import build_arm
    from bayesarb.plugins import get_host
    from bayesarb.scenario import load_scenario
    from bayesarb_khepera.sensors import IR_TABLE_MM, IR_TABLE_VALUES

    host = get_host()
    print(f"arm {args.arm}, {args.episodes} episodes per scenario, seeds = scenario seed + {args.seed} + k")
    print(f"{'scenario':<22}{'collisions':>11}{'sight->contact median':>23}{'p90':>7}{'min':>7}"
          f"{'turn 90°':>10}{'clear 0.14 m':>14}")
    for name in SCENARIOS:
        s = load_scenario(ROOT / "scenarios" / f"{name}.yaml")
        ctrl = build_arm(s, args.arm, host)
        threshold = float((s.controller.perception_params or {}).get("presence_threshold", 100.0))
        seeing = float(np.interp(threshold, IR_TABLE_VALUES[::-1], IR_TABLE_MM[::-1])) / 1000.0
        margins = []
        for k in range(args.episodes):
            r = ctrl.run(int(s.seed) + args.seed + k, trace=True, truth=True)
            hit = str(r.summary["collided_with"] or "").removeprefix("robot:")
            if r.summary["outcome"] != "collision" or hit not in {m.name for m in s.moving_obstacles}:
                continue
            first = None
            for row in r.trace:
                m = (row.get("truth") or {}).get("moving")
                if m is not None and m["name"] == hit and m["distance"] < seeing:
                    first = row["time"] if first is None else first
                elif first is not None and (m is None or m["distance"] >= seeing):
                    first = None  # lost again: the sighting that ends in contact starts later
            contact = r.trace[-1]["time"]
            if first is not None:
                margins.append(contact - first)
        vmax = s.robot.max_speed
        axle = float(s.robot.wheel_distance)
        turn = (math.pi / 2) / (2 * 0.5 * vmax / axle)
        clear = 0.14 / vmax
        if margins:
            print(f"{name:<22}{len(margins):>11}{np.median(margins):>21.2f} s{np.percentile(margins, 90):>6.2f}s"
                  f"{min(margins):>6.2f}s{turn:>9.2f}s{clear:>13.2f}s")
        else:
            print(f"{name:<22}{0:>11}{'-':>23}{'-':>7}{'-':>7}{turn:>9.2f}s{clear:>13.2f}s")
    return 0


if __name__ == "__main__":
    sys.exit(main())
