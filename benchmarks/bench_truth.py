"""What recording the ground truth costs: traced episodes with and without ``truth``.

    .venv/bin/python benchmarks/bench_truth.py [--scenario scenarios/paper.yaml] [--trials 10]

Runs the first ``--trials`` seeds of the scenario's proposed arm three ways in this
process (one core): untraced, traced (what ``--out`` records for the traced trials) and
traced with the ground truth (``--truth``), each twice, keeping the faster pass; prints
the ticks per second and the ratios against the untraced run of the same pass. The
ground truth is only computed for traced episodes, so an untraced run pays nothing.
"""

from __future__ import annotations

import argparse
import time
from pathlib import Path

REPO = Path(__file__).resolve().parent.parent


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--scenario", default=str(REPO / "scenarios" / "paper.yaml"))
    ap.add_argument("--trials", type=int, default=10)
    args = ap.parse_args()

    from bayesarb.control import Controller
    from bayesarb.experiment import trial_seeds
    from bayesarb.scenario import load_scenario

    scenario = load_scenario(args.scenario)
    seeds = trial_seeds(scenario.seed, args.trials)
    controller = Controller(scenario, arm="proposed")
    modes = {"untraced": {}, "traced": {"trace": True}, "traced + truth": {"trace": True, "truth": True}}
    best: dict[str, tuple[float, int]] = {}
    for _ in range(2):
        for mode, kwargs in modes.items():
            started = time.perf_counter()
            ticks = sum(controller.run(s, **kwargs).summary["ticks"] for s in seeds)
            wall = time.perf_counter() - started
            if mode not in best or wall < best[mode][0]:
                best[mode] = (wall, ticks)
    controller.close()
    base = best["untraced"][0]
    print(f"{scenario.name}: proposed arm, {args.trials} episodes, {best['untraced'][1]} ticks, one core")
    for mode, (wall, ticks) in best.items():
        print(f"  {mode:<15} {wall:7.2f} s  {ticks / wall:8.0f} ticks/s  x{wall / base:.2f} of untraced")
    print(f"  the ground truth adds x{best['traced + truth'][0] / best['traced'][0]:.2f} to a traced episode")


if __name__ == "__main__":
    main()
