"""Wall time of ``bayesarb compare`` (both arms) with one worker against two.

    .venv/bin/python benchmarks/bench_compare.py [--scenario scenarios/paper.yaml] [--trials 60]

Prints the wall time of each run, the speed-up of ``--jobs 2`` over ``--jobs 1``, and
checks that both runs printed the same numbers (the result must not depend on --jobs).
The issue's target: 60 trials per arm on the paper scenario in at most 30 s on 2 cores.
Run it on an otherwise idle machine: other processes on the cores show up in the figures.
"""

from __future__ import annotations

import argparse
import os
import subprocess
import sys
import time
from pathlib import Path

REPO = Path(__file__).resolve().parent.parent


def timed_compare(scenario: str, trials: int, jobs: int) -> tuple[float, str]:
    exe = Path(sys.executable).with_name("bayesarb")
    cmd = [str(exe), "compare", scenario, "--trials", str(trials), "--jobs", str(jobs), "--no-progress", "--json"]
    start = time.perf_counter()
    proc = subprocess.run(cmd, cwd=REPO, capture_output=True, text=True)
    wall = time.perf_counter() - start
    if proc.returncode != 0:
        sys.exit(f"{' '.join(cmd)} failed ({proc.returncode}): {proc.stderr.strip()}")
    return wall, proc.stdout


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--scenario", default="scenarios/paper.yaml")
    ap.add_argument("--trials", type=int, default=60)
    args = ap.parse_args()
    print(f"bayesarb compare {args.scenario} --trials {args.trials} (both arms: {2 * args.trials} episodes), "
          f"{os.cpu_count()} cores, load average {os.getloadavg()[0]:.2f}")
    one, out1 = timed_compare(args.scenario, args.trials, 1)
    print(f"  --jobs 1: {one:6.1f} s wall ({1000 * one / (2 * args.trials):.0f} ms per episode)")
    two, out2 = timed_compare(args.scenario, args.trials, 2)
    print(f"  --jobs 2: {two:6.1f} s wall ({1000 * two / (2 * args.trials):.0f} ms per episode)")
    print(f"  speed-up jobs 2 / jobs 1: {one / two:.2f}x; target <= 30 s: "
          f"{'met' if two <= 30 else 'NOT met'} ({two:.1f} s)")
    same = out1 == out2
    print(f"  same numbers for --jobs 1 and --jobs 2: {'yes' if same else 'NO'}")
    return 0 if same else 1


if __name__ == "__main__":
    sys.exit(main())
