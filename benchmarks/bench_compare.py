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
import resource
import subprocess
import sys
import time
from pathlib import Path

REPO = Path(__file__).resolve().parent.parent


def timed_compare(scenario: str, trials: int, jobs: int) -> tuple[float, float, str]:
    """Wall time, CPU time (user + system of the command and its workers) and stdout."""
    exe = Path(sys.executable).with_name("bayesarb")
    cmd = [str(exe), "compare", scenario, "--trials", str(trials), "--jobs", str(jobs), "--no-progress", "--json"]
    before = resource.getrusage(resource.RUSAGE_CHILDREN)
    start = time.perf_counter()
    proc = subprocess.run(cmd, cwd=REPO, capture_output=True, text=True)
    wall = time.perf_counter() - start
    after = resource.getrusage(resource.RUSAGE_CHILDREN)
    cpu = (after.ru_utime - before.ru_utime) + (after.ru_stime - before.ru_stime)
    if proc.returncode != 0:
        sys.exit(f"{' '.join(cmd)} failed ({proc.returncode}): {proc.stderr.strip()}")
    return wall, cpu, proc.stdout


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--scenario", default="scenarios/paper.yaml")
    ap.add_argument("--trials", type=int, default=60)
    args = ap.parse_args()
    print(f"bayesarb compare {args.scenario} --trials {args.trials} (both arms: {2 * args.trials} episodes), "
          f"{os.cpu_count()} cores, load average {os.getloadavg()[0]:.2f}")
    n = 2 * args.trials
    one, cpu1, out1 = timed_compare(args.scenario, args.trials, 1)
    print(f"  --jobs 1: {one:6.1f} s wall, {cpu1:6.1f} s CPU ({1000 * cpu1 / n:.0f} ms CPU per episode)")
    two, cpu2, out2 = timed_compare(args.scenario, args.trials, 2)
    print(f"  --jobs 2: {two:6.1f} s wall, {cpu2:6.1f} s CPU ({1000 * cpu2 / n:.0f} ms CPU per episode)")
    # on a busy machine the wall times include other processes' share of the cores;
    # CPU / 2 is what --jobs 2 would take on two idle cores with perfect balance
    print(f"  idle-machine estimate for --jobs 2: {cpu2 / 2:.1f} s (CPU time / 2)")
    print(f"  speed-up jobs 2 / jobs 1: {one / two:.2f}x; target <= 30 s: "
          f"{'met' if two <= 30 else 'NOT met'} ({two:.1f} s)")
    same = out1 == out2
    print(f"  same numbers for --jobs 1 and --jobs 2: {'yes' if same else 'NO'}")
    return 0 if same else 1


if __name__ == "__main__":
    sys.exit(main())
