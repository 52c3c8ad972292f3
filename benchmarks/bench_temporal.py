"""Benchmark: one filtered tick of a temporal network against one static query, on the
exact engine, same run, one core.

Networks (paper-sized):

* ``static``: the paper's network ``bayesarb:paper_bayes`` queried as the control loop
  does every tick (soft evidence on distance0..7, distance_of_obstacles and the four
  direction nodes, hard evidence on previous_behavior): the baseline of the ratio;
* ``temporal``: the motion-aware network ``bayesarb:motion_bayes`` (the paper's plus the
  carried ``obstacle`` node, ``motion_seen`` and ``yield_to``), one tick of the filter
  with the same evidence plus ``motion_seen`` — one static query on the slice with the
  previous joint as soft evidence on ``@prev``, then the joint handed on;
* ``temporal, junction tree``: the same with ``compiled=False``.

Printed: median microseconds per call over ``--repeats`` calls cycling over distinct
evidence rows, and the ratio to ``static`` (the aim: at most 2).

Run: ``.venv/bin/python benchmarks/bench_temporal.py [--repeats N] [--json]``.
"""

from __future__ import annotations

import argparse
import os
import statistics
import sys
import time


def _parse() -> argparse.Namespace:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--repeats", type=int, default=3000)
    p.add_argument("--seed", type=int, default=0)
    p.add_argument("--json", action="store_true")
    return p.parse_args()


ARGS = _parse() if __name__ == "__main__" else None
if ARGS is not None:
    for var in ("OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS", "MKL_NUM_THREADS"):
        os.environ[var] = "1"

import numpy as np  # noqa: E402

from bayesarb.bayesnet import Evidence, load_bayesnet  # noqa: E402
from bayesarb_exact.engine import ExactEngine  # noqa: E402

SOFT = [f"distance{i}" for i in range(8)] + ["distance_of_obstacles", "left_object", "right_object",
                                             "front_object", "rear_object"]


def rows(model, rng, n, extra=()):
    out = []
    for _ in range(n):
        soft = {k: rng.uniform(0.05, 1.0, model.node(k).cardinality).tolist() for k in (*SOFT, *extra)}
        prev = model.node("previous_behavior").states
        out.append(Evidence(hard={"previous_behavior": prev[int(rng.integers(len(prev)))]}, soft=soft))
    return out


def timed(engine, evs, repeats):
    engine.reset()
    for ev in evs[:50]:  # warm the plan caches
        engine.posteriors(ev)
    times = []
    n = len(evs)
    for i in range(repeats):
        ev = evs[i % n]
        t0 = time.perf_counter()
        engine.posteriors(ev)
        times.append(time.perf_counter() - t0)
    return statistics.median(times) * 1e6


def main() -> int:
    args = ARGS
    rng = np.random.default_rng(args.seed)
    paper = load_bayesnet("bayesarb:paper_bayes")
    motion = load_bayesnet("bayesarb:motion_bayes")
    static_rows = rows(paper, rng, 500)
    temporal_rows = rows(motion, rng, 500, extra=("motion_seen",))
    results = {
        "static": timed(ExactEngine(paper), static_rows, args.repeats),
        "temporal": timed(ExactEngine(motion), temporal_rows, args.repeats),
        "temporal, junction tree": timed(ExactEngine(motion, compiled=False), temporal_rows, args.repeats),
    }
    base = results["static"]
    if args.json:
        import json
        print(json.dumps({k: {"us_per_call": v, "ratio": v / base} for k, v in results.items()}, indent=2))
        return 0
    print(f"exact engine, one core, median of {args.repeats} calls, seed {args.seed}")
    print(f"{'query':<28}{'us/call':>10}{'vs static':>11}")
    for k, v in results.items():
        print(f"{k:<28}{v:>10.1f}{v / base:>10.2f}x")
    return 0


if __name__ == "__main__":
    sys.exit(main())
