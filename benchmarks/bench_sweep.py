"""Throughput of one 1,000-trial sweep on every executor.

    .venv/bin/python benchmarks/bench_sweep.py [--sweep benchmarks/sweep_1000.yaml]

Runs the same sweep on 1 local process (the baseline, in this process), on 2 local
worker processes and on a 2-worker Dask LocalCluster, and prints for each the wall time,
trials per second and the parallel efficiency T1 / (n x Tn) against the 1-process run
of the same invocation. Dask's own start-up (scheduler and worker processes) is timed
apart and not counted in its run. Every run must give the same per-trial results.

On a shared machine the wall-time efficiency also measures the other processes on the
cores, so the CPU time of each run (this process and its worker processes, reaped at
the end) is printed too: CPU efficiency = CPU(1 process) / CPU(n workers) is the share
of the parallel run's CPU that went into the work the single process did (the rest is
the executor's overhead: forking, pickling, controllers built in every worker).
Targets: efficiency >= 0.85 on 2 local processes, >= 0.8 on the 2-worker LocalCluster.
Run it on an otherwise idle machine: other processes on the cores show up in the figures.
"""

from __future__ import annotations

import argparse
import os
import resource
import sys
import time
from pathlib import Path

REPO = Path(__file__).resolve().parent.parent


def _cpu() -> float:
    total = 0.0
    for who in (resource.RUSAGE_SELF, resource.RUSAGE_CHILDREN):
        r = resource.getrusage(who)
        total += r.ru_utime + r.ru_stime
    return total


def _self_cpu() -> float:
    r = resource.getrusage(resource.RUSAGE_SELF)
    return r.ru_utime + r.ru_stime


def run(executor, plan) -> tuple[float, float, dict]:
    outcomes = []
    cpu0 = _cpu()
    start = time.perf_counter()
    executor.run(plan.job(), plan.trials(), outcomes.append)
    wall = time.perf_counter() - start
    return wall, cpu0, {o.trial.key: o.summary for o in outcomes}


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
    t1, c0, ref = run(LocalExecutor(1), plan)
    rows.append(("local, 1 process", 1, t1, _cpu() - c0, None))
    t2, c0, got = run(LocalExecutor(2), plan)
    rows.append(("local, 2 processes", 2, t2, _cpu() - c0, None))  # the workers are reaped by now
    assert got == ref, "2 local processes gave other results than 1"
    if not args.skip_dask:
        dask = DaskExecutor(workers=2)
        dask.start()
        try:
            # the workers' CPU during the run only (not their start-up imports), plus this
            # process's (the client, the scheduler and the nannies live here)
            w0 = dask.client.run(_self_cpu)
            s0 = _self_cpu()
            td, _, got = run(dask, plan)
            cpu_d = _self_cpu() - s0 + sum(v - w0[k] for k, v in dask.client.run(_self_cpu).items())
        finally:
            dask.close()
        rows.append(("dask LocalCluster, 2 workers", 2, td, cpu_d, dask.startup_s))
        assert got == ref, "Dask gave other results than 1 local process"
    cpu1 = rows[0][3]
    print(f"{'executor':<30} {'wall s':>7} {'trials/s':>9} {'efficiency':>10} {'CPU s':>7} {'CPU eff.':>8}  start-up")
    for name, n, wall, cpu, startup in rows:
        eff = t1 / (n * wall)
        extra = f"  {startup:.2f} s (not counted)" if startup is not None else ""
        print(f"{name:<30} {wall:7.2f} {plan.total / wall:9.1f} {eff:10.2f} {cpu:7.2f} {cpu1 / cpu:8.2f}{extra}")
    print(f"load average {os.getloadavg()[0]:.2f} at the end; identical per-trial results on every executor")
    return 0


if __name__ == "__main__":
    sys.exit(main())
