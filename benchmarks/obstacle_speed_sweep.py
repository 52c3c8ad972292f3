"""Sensitivity of the paper comparison to the moving obstacles' speed.

The paper does not give the obstacle robots' speed; `scenarios/paper.yaml` uses 0.05 m/s
(half the robot's top speed). This script reruns both arms with the wanderers at other
speeds, everything else unchanged, and prints success rates with 95% Wilson intervals
and Fisher's p.

Usage::

    .venv/bin/python benchmarks/obstacle_speed_sweep.py [--trials 60] [--speeds 0.03,0.05,0.08,0.1]
"""

from __future__ import annotations

import argparse
import time
from pathlib import Path

from bayesarb.experiment import compare_statistics, run_trials
from bayesarb.scenario import load_scenario

ROOT = Path(__file__).resolve().parents[1]


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--scenario", default=str(ROOT / "scenarios" / "paper.yaml"))
    ap.add_argument("--trials", type=int, default=60)
    ap.add_argument("--speeds", default="0.03,0.05,0.08,0.1")
    ap.add_argument("--jobs", type=int, default=None)
    args = ap.parse_args()
    base = load_scenario(args.scenario)
    print(f"scenario {base.name}, {args.trials} trials per arm from seed {base.seed}")
    print(f"{'speed m/s':>9}  {'baseline':>24}  {'proposed':>24}  {'Fisher p':>9}  {'wall s':>6}")
    for speed in [float(s) for s in args.speeds.split(",")]:
        moving = [m.model_copy(update={"speed": speed}) for m in base.moving_obstacles]
        scenario = base.with_overrides(moving_obstacles=moving)
        t0 = time.perf_counter()
        results = run_trials(scenario, trials=args.trials, jobs=args.jobs)
        stats = compare_statistics(results)
        arms = stats["arms"]

        def cell(arm: str) -> str:
            a = arms[arm]
            lo, hi = a["ci95"]
            return f"{a['success_rate']:.0%} [{lo:.0%}, {hi:.0%}]"

        print(f"{speed:9.2f}  {cell('baseline'):>24}  {cell('proposed'):>24}  {stats['fisher_p']:9.2g}  "
              f"{time.perf_counter() - t0:6.1f}")


if __name__ == "__main__":
    main()
