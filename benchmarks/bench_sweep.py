"""Throughput of one 1,000-trial sweep on every executor.

    .venv/bin/python benchmarks/bench_sweep.py [--sweep benchmarks/sweep_1000.yaml]

Runs the same sweep on 1 local process (the baseline, in this process), on 2 local
worker processes and on a 2-worker Dask LocalCluster, and prints for each the wall time,
trials per second and the parallel efficiency T1 / (n x Tn) against the 1-process run
of the same invocation. Dask's own start-up (scheduler and worker processes) is timed
apart and not counted in its run. Every run must give the same per-trial results.
Targets: efficiency >= 0.85 on 2 local processes, >= 0.8 on the 2-worker LocalCluster.
Run it on an otherwise idle machine: other processes on the cores show up in the figures.
"""

from __future__ import annotations

import argparse
import os
import sys
import time
from pathlib import Path

REPO = Path(__file__).resolve().parent.parent


def run(executor, plan) -> tuple[float, dict]:
    outcomes = []
    start = time.perf_counter()
    executor.run(plan.job(), plan.trials(), outcomes.append)
    wall = time.perf_counter() - start
    return wall, {o.trial.key: o.summary for o in outcomes}


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--sweep", default=str(REPO / "benchmarks" / "sweep_1000.yaml"))
    ap.add_argument("--skip-dask", action="store_true")
    args = ap.parse_args()
    from bayesarb.executors import DaskExecutor, LocalExecutor
    from bayesarb.sweep import load_sweep

    plan = load_sweep(args.sweep)
    print(f"sweep {plan.name}: {plan.total} trials, {len(plan.points)} points; {os.cpu_count()} cores; "
          f"load average {os.getloadavg()[0]:.2f} at start")
    rows = []
    t1, ref = run(LocalExecutor(1), plan)
    rows.append(("local, 1 process", 1, t1, None))
    t2, got = run(LocalExecutor(2), plan)
    assert got == ref, "2 local processes gave other results than 1"
    rows.append(("local, 2 processes", 2, t2, None))
    if not args.skip_dask:
        dask = DaskExecutor(workers=2)
        dask.start()
        try:
            td, got = run(dask, plan)
        finally:
            dask.close()
        assert got == ref, "Dask gave other results than 1 local process"
        rows.append(("dask LocalCluster, 2 workers", 2, td, dask.startup_s))
    print(f"{'executor':<30} {'wall s':>7} {'trials/s':>9} {'efficiency':>10}  start-up")
    for name, n, wall, startup in rows:
        eff = t1 / (n * wall)
        extra = f"  {startup:.2f} s (not counted)" if startup is not None else ""
        print(f"{name:<30} {wall:7.2f} {plan.total / wall:9.1f} {eff:10.2f}{extra}")
    print(f"load average {os.getloadavg()[0]:.2f} at the end; identical per-trial results on every executor")
    return 0


if __name__ == "__main__":
    sys.exit(main())
