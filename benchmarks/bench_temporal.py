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
* ``temporal, junction tree``: the same with ``compiled=False``;
* ``static, the motion network``: the motion-aware network made static (each
  ``NODE@prev`` parent summed out against its initial distribution, so nothing is
  carried), with the same evidence: the same slice without the filtering, so
  ``temporal`` against it is what filtering itself costs.

The evidence is the control loop's: the paper's nodes plus ``motion_seen``,
``ahead_seen``, ``behind_seen`` and ``receding`` for the motion network. Printed: median
microseconds per call over ``--repeats`` calls cycling over distinct evidence rows, and
the ratios to ``static`` and to the motion network's static query (the aim: at most 2).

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


def without_carry(model):
    """The temporal model as a static network: every ``NODE@prev`` parent summed out
    against ``NODE``'s initial distribution."""
    from bayesarb.bayesnet import bayesnet_from_dict
    from bayesarb.temporal import PREV_SUFFIX, is_prev

    doc = model.to_dict()
    initial = doc.pop("temporal")["initial"]
    for node in doc["nodes"]:
        parents = node.get("parents", [])
        cpt = np.asarray(node["cpt"], dtype=float)
        for p in [p for p in parents if is_prev(p)]:
            axis = parents.index(p)
            cpt = np.tensordot(np.asarray(initial[p[: -len(PREV_SUFFIX)]]), cpt, axes=([0], [axis]))
            parents = parents[:axis] + parents[axis + 1:]
        node["parents"], node["cpt"] = parents, cpt.tolist()
        if not parents:
            del node["parents"]
    return bayesnet_from_dict(doc)


def main() -> int:
    args = ARGS
    rng = np.random.default_rng(args.seed)
    paper = load_bayesnet("bayesarb:paper_bayes")
    motion = load_bayesnet("bayesarb:motion_bayes")
    static_rows = rows(paper, rng, 500)
    temporal_rows = rows(motion, rng, 500, extra=("motion_seen", "ahead_seen", "behind_seen", "receding"))
    flat = without_carry(motion)
    engines = {
        "static": (ExactEngine(paper), static_rows),
        "static, the motion network": (ExactEngine(flat), temporal_rows),
        "temporal": (ExactEngine(motion), temporal_rows),
        "temporal, junction tree": (ExactEngine(motion, compiled=False), temporal_rows),
    }
    runs: dict[str, list[float]] = {k: [] for k in engines}
    for _ in range(3):  # the queries take turns, so a change in load hits all alike
        for k, (engine, evs) in engines.items():
            runs[k].append(timed(engine, evs, args.repeats))
    results = {k: min(v) for k, v in runs.items()}
    base, own = results["static"], results["static, the motion network"]
    load = ", ".join(f"{v:.1f}" for v in os.getloadavg())
    if args.json:
        import json
        print(json.dumps({k: {"us_per_call": v, "ratio": v / base, "ratio_same_network": v / own}
                          for k, v in results.items()} | {"load_average": load}, indent=2))
        return 0
    print(f"exact engine, one core, median of {args.repeats} calls, fastest of 3 turns, seed {args.seed}, "
          f"load average {load}")
    print(f"{'query':<30}{'us/call':>10}{'vs static':>11}{'vs motion static':>18}")
    for k, v in results.items():
        print(f"{k:<30}{v:>10.1f}{v / base:>10.2f}x{v / own:>17.2f}x")
    return 0


if __name__ == "__main__":
    sys.exit(main())
