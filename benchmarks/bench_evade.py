"""What ``evade`` costs: the ``motion`` arm (with the particle filter of ``khepera-evade``)
against ``motion-noevade`` (without it) on the same episodes, in one process.

    .venv/bin/python benchmarks/bench_evade.py [--scenario scenarios/paper.yaml] [--episodes 20]
        [--seed S] [--particles 500,1000]

Runs the episodes of ``bayesarb compare SCENARIO --trials N`` (the same seeds) for each
arm, one after the other, and prints milliseconds per tick, the ratio against
``motion-noevade`` measured in the same run, and the ticks on which ``evade`` ran. With
``--particles`` the ``motion`` arm is also run with other particle counts per track (set
on the built arm's perception, which draws its filter afresh at every episode start).
"""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path
from typing import Any

ROOT = Path(__file__).resolve().parents[1]


def _run(ctrl: Any, seeds: list[int]) -> tuple[float, int, int]:
    """Seconds, ticks, and ticks on which ``evade`` ran, over the episodes of ``seeds``."""
    ticks = evading = 0
    start = time.perf_counter()
    for seed in seeds:
        episode = ctrl.start(seed, detail=False)
        result = episode.step()
        while True:
            ticks += 1
            evading += result.running == "evade"
            if result.outcome is not None:
                break
            result = episode.step()
    return time.perf_counter() - start, ticks, evading


def main() -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--scenario", default=str(ROOT / "scenarios" / "paper.yaml"))
    p.add_argument("--episodes", type=int, default=20)
    p.add_argument("--seed", type=int, default=None, help="base seed (default: the scenario's)")
    p.add_argument("--particles", default="", help="comma-separated particle counts to run motion with too")
    args = p.parse_args()
    from bayesarb.arms import build_arm
    from bayesarb.experiment import trial_seeds
    from bayesarb.plugins import get_host
    from bayesarb.scenario import load_scenario

    s = load_scenario(args.scenario)
    base = int(s.seed) if args.seed is None else args.seed
    seeds = trial_seeds(base, args.episodes)
    host = get_host()
    print(f"{s.name}: {args.episodes} episodes from base seed {base} (bayesarb compare's seeds), one process")
    print(f"{'arm':<24}{'ticks':>8}{'ms/tick':>10}{'ratio':>8}{'evade ticks':>13}")
    rows: list[tuple[str, Any]] = [("motion-noevade", build_arm(s, "motion-noevade", host)),
                                   ("motion", build_arm(s, "motion", host))]
    for n in (int(v) for v in args.particles.split(",") if v):
        ctrl = build_arm(s, "motion", host)
        ctrl.perception.particles = n
        rows.append((f"motion, {n} particles", ctrl))
    reference = None
    for label, ctrl in rows:
        seconds, ticks, evading = _run(ctrl, seeds)
        per_tick = 1000.0 * seconds / max(ticks, 1)
        reference = per_tick if reference is None else reference
        print(f"{label:<24}{ticks:>8}{per_tick:>10.3f}{per_tick / reference:>7.2f}x{evading:>13}", flush=True)
        ctrl.close()
    return 0


if __name__ == "__main__":
    sys.exit(main())
