"""Behavior network scaling: ticks per second of the vectorized dynamics on seeded
random networks of 10, 100 and 1,000 modules (about ten internal links per module),
against the plain-Python loop reference measured in the same run.

    .venv/bin/python benchmarks/bench_behaviornet.py [--ticks N] [--sizes 10,100,1000]

The state changes every tick (a seeded random half of the propositions is true) and a
tenth of the modules get β = ξ, so every kind of link is exercised. A tick includes
building its TickRecord (activation and executable dicts; components are read lazily).
"""

from __future__ import annotations

import argparse
import time

import numpy as np

from bayesarb.testing.behaviornet import random_behavior_network
from bayesarb_maes import make_maes, make_min_cho
from bayesarb_maes.reference import ReferenceMaes, ReferenceMinCho


def _inputs(spec, n, seed=0):
    rng = np.random.default_rng(seed)
    props = sorted(spec.propositions)
    names = [m.name for m in spec.modules]
    out = []
    for _ in range(n):
        state = frozenset(p for p in props if rng.random() < 0.5)
        bias = {m: spec.parameters.xi for m in names if rng.random() < 0.1}
        out.append((state, bias))
    return out


def _time(net, inputs, min_seconds=0.3):
    net.reset()
    ticks, start = 0, time.perf_counter()
    while True:
        for state, bias in inputs:
            net.step(state, bias)
        ticks += len(inputs)
        elapsed = time.perf_counter() - start
        if elapsed >= min_seconds:
            return ticks / elapsed


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--ticks", type=int, default=50, help="distinct inputs cycled through")
    ap.add_argument("--sizes", default="10,100,1000")
    args = ap.parse_args()
    sizes = [int(s) for s in args.sizes.split(",")]
    print(f"{'dynamics':8} {'modules':>7} {'links':>7} {'ticks/s':>10} {'ms/tick':>8} "
          f"{'loop ticks/s':>12} {'speed-up':>9}")
    for dyn, fast, slow in (("maes", make_maes, ReferenceMaes), ("min-cho", make_min_cho, ReferenceMinCho)):
        for n in sizes:
            spec = random_behavior_network(n, seed=n)
            links = spec.links.number_of_edges()
            inputs = _inputs(spec, args.ticks)
            t0 = time.perf_counter()
            net = fast(spec)
            build_ms = (time.perf_counter() - t0) * 1e3
            rate = _time(net, inputs)
            # the loop reference is O(n² · list lengths): fewer ticks at 1,000 modules
            ref_inputs = inputs[: max(1, min(len(inputs), 2000 // n))]
            ref_rate = _time(slow(spec), ref_inputs, min_seconds=0.5 if n < 1000 else 0.0)
            print(f"{dyn:8} {n:7d} {links:7d} {rate:10.0f} {1e3 / rate:8.3f} {ref_rate:12.2f} "
                  f"{rate / ref_rate:8.0f}x   (build {build_ms:.1f} ms)")


if __name__ == "__main__":
    main()
