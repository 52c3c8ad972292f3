"""Benchmark of the exact engine (``bayesarb_exact``) on one core: its compiled circuit
against its junction tree, side by side in one run.

Networks: the paper-sized example ``scenarios/examples/avoid_moving_obstacles.yaml``
(soft evidence on distance0..7, with and without hard evidence on previous_behavior),
the paper's own network ``bayesarb:paper_bayes`` (``framework/bayesarb/models/paper_bayes.yaml``) when present (soft
evidence on distance0..7, alone and with hard evidence on every other root), and seeded
random networks of 50 and 100 nodes. For each, two engines on the same rows:

* ``compiled``: the default engine (the pattern's compiled circuit when it has one;
  the "path" column says which path answered);
* ``junction tree``: the same engine with ``compiled=False`` (the junction-tree path,
  the engine as it was before the circuit), the baseline of every ratio;

and per engine:

* single: median wall time of one ``posteriors`` call (every marginal), cycling over
  distinct evidence rows of one pattern;
* batch: rows per second of ``posteriors_batch``.

Run: ``.venv/bin/python benchmarks/bench_exact.py [--repeats N] [--rows N] [--json]``.
BLAS is pinned to one thread before numpy loads (``--threads`` changes it).
"""

from __future__ import annotations

import argparse
import json
import os
import statistics
import sys
import time
from pathlib import Path


def _parse() -> argparse.Namespace:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--repeats", type=int, default=3000, help="single queries timed per network")
    p.add_argument("--rows", type=int, default=20000, help="rows per batch")
    p.add_argument("--seed", type=int, default=0)
    p.add_argument("--threads", type=int, default=1, help="BLAS threads (default 1: one core)")
    p.add_argument("--json", action="store_true")
    return p.parse_args()


ARGS = _parse() if __name__ == "__main__" else None
if ARGS is not None:
    for var in ("OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS", "MKL_NUM_THREADS"):
        os.environ[var] = str(ARGS.threads)

import numpy as np  # noqa: E402  (after the thread pinning)

from bayesarb.bayesnet import BayesianNetwork, Evidence, bayesnet_from_dict, load_bayesnet  # noqa: E402
from bayesarb_exact.engine import ExactEngine  # noqa: E402

ROOT = Path(__file__).resolve().parents[1]


def random_network(n: int, seed: int, window: int = 8, max_parents: int = 3) -> BayesianNetwork:
    """A seeded random DAG: each node draws up to ``max_parents`` parents among the
    ``window`` nodes before it (bounded treewidth, like real models), 2-4 states."""
    rng = np.random.default_rng(seed)
    cards = [int(rng.integers(2, 5)) for _ in range(n)]
    nodes = []
    for i in range(n):
        pool = list(range(max(0, i - window), i))
        m = int(rng.integers(0, min(max_parents, len(pool)) + 1)) if pool else 0
        parents = sorted(rng.choice(pool, m, replace=False).tolist()) if m else []
        shape = [cards[p] for p in parents] + [cards[i]]
        cpt = rng.dirichlet(np.ones(cards[i]), size=int(np.prod(shape[:-1]))).reshape(shape)
        nodes.append({"name": f"x{i}", "states": [f"s{j}" for j in range(cards[i])],
                      "parents": [f"x{p}" for p in parents], "cpt": cpt.tolist()})
    return bayesnet_from_dict({"name": f"random{n}", "nodes": nodes})


def sample_rows(model: BayesianNetwork, hard: list[str], soft: list[str], n: int, seed: int) -> list[Evidence]:
    """Evidence rows drawn from ancestral samples, so every row is possible."""
    rng = np.random.default_rng(seed)
    order = list(model.topological_order)
    rows = []
    for _ in range(n):
        value: dict[str, int] = {}
        for name in order:
            node = model.node(name)
            p = node.cpt[tuple(value[q] for q in node.parents)]
            value[name] = int(rng.choice(node.cardinality, p=p))
        h = {k: model.node(k).states[value[k]] for k in hard}
        s = {}
        for k in soft:
            lik = rng.uniform(0.05, 0.4, model.node(k).cardinality)
            lik[value[k]] = rng.uniform(0.6, 1.0)
            s[k] = lik.tolist()
        rows.append(Evidence(hard=h, soft=s))
    return rows


def time_single(engine: ExactEngine, rows: list[Evidence], repeats: int) -> float:
    """Median µs of one query, over ``repeats`` calls timed in groups of 20."""
    engine.posteriors(rows[0])
    group = 20
    samples = []
    k = 0
    for _ in range(max(1, repeats // group)):
        batch = [rows[(k + j) % len(rows)] for j in range(group)]
        k += group
        t0 = time.perf_counter()
        for ev in batch:
            engine.posteriors(ev)
        samples.append((time.perf_counter() - t0) / group)
    return statistics.median(samples) * 1e6


def time_batch(engine: ExactEngine, model: BayesianNetwork, rows: list[Evidence], n_rows: int) -> float:
    tiled = [rows[i % len(rows)] for i in range(n_rows)]
    batch = model.batch(tiled)
    engine.posteriors_batch(batch)
    runs = []
    for _ in range(3):
        t0 = time.perf_counter()
        engine.posteriors_batch(batch)
        runs.append(time.perf_counter() - t0)
    return n_rows / statistics.median(runs)


def cases(seed: int) -> list[tuple[str, BayesianNetwork, list[str], list[str]]]:
    out = []
    example = load_bayesnet(ROOT / "scenarios" / "examples" / "avoid_moving_obstacles.yaml")
    dist = [f"distance{i}" for i in range(8)]
    out.append(("paper-size example, soft d0..7", example, [], dist))
    out.append(("paper-size example, soft d0..7 + hard previous_behavior", example, ["previous_behavior"], dist))
    paper = ROOT / "framework" / "bayesarb" / "models" / "paper_bayes.yaml"
    if paper.is_file():
        model = load_bayesnet(paper)
        roots = [n.name for n in model.nodes if not n.parents and n.name not in dist]
        out.append(("paper network (bayesarb:paper_bayes), soft d0..7", model, [], dist))
        out.append(("paper network, soft d0..7 + hard other roots", model, roots, dist))
    rng = np.random.default_rng(seed)
    for n in (50, 100):
        model = random_network(n, seed + n)
        names = rng.permutation(model.node_names).tolist()
        out.append((f"random {n} nodes, 8 soft + 4 hard", model, names[8:12], names[:8]))
    return out


def main() -> int:
    args = ARGS or _parse()
    results = []
    load = ", ".join(f"{x:.1f}" for x in os.getloadavg()) if hasattr(os, "getloadavg") else "?"
    for label, model, hard, soft in cases(args.seed):
        rows = sample_rows(model, hard, soft, 200, args.seed)
        engine = ExactEngine(model)
        tree = ExactEngine(model, compiled=False)
        single = time_single(engine, rows, args.repeats)
        path = engine.metadata["path"]
        single_jt = time_single(tree, rows, args.repeats)
        batch = time_batch(engine, model, rows, args.rows)
        batch_path = engine.metadata["path"]
        batch_jt = time_batch(tree, model, rows, args.rows)
        info = engine.plan_for(rows[0]).info
        circuit = info["circuit"]
        results.append({
            "network": label, "nodes": len(model), "path": path, "batch_path": batch_path,
            "circuit_ops": circuit.get("array_ops"), "circuit_entries": circuit.get("table_entries"),
            "junction_tree_steps": info["dynamic_steps"],
            "single_median_us": single, "single_junction_tree_us": single_jt,
            "batch_rows_per_s": batch, "batch_junction_tree_rows_per_s": batch_jt,
            "single_speedup": single_jt / single, "batch_speedup": batch / batch_jt,
        })
    if args.json:
        print(json.dumps({"threads": args.threads, "load_average": load, "results": results}, indent=2))
        return 0
    head = ("network", "nodes", "path (single/batch)", "ops", "entries", "single µs", "JT µs", "×",
            "batch rows/s", "JT rows/s", "×")
    table = [head]
    short = {"compiled circuit": "circuit", "junction tree": "JT"}
    for r in results:
        table.append((r["network"], str(r["nodes"]), f"{short[r['path']]}/{short[r['batch_path']]}",
                      str(r["circuit_ops"] or "-"), str(r["circuit_entries"] or "-"),
                      f"{r['single_median_us']:.1f}", f"{r['single_junction_tree_us']:.1f}",
                      f"{r['single_speedup']:.1f}", f"{r['batch_rows_per_s']:,.0f}",
                      f"{r['batch_junction_tree_rows_per_s']:,.0f}", f"{r['batch_speedup']:.1f}"))
    widths = [max(len(row[c]) for row in table) for c in range(len(head))]
    for i, row in enumerate(table):
        print("  ".join(v.ljust(w) if c in (0, 2) else v.rjust(w) for c, (v, w) in enumerate(zip(row, widths))))
        if i == 0:
            print("  ".join("-" * w for w in widths))
    print(f"\nBLAS threads: {args.threads}; python {sys.version.split()[0]}, numpy {np.__version__}; "
          f"load average {load}; JT = the same engine with compiled=False; "
          f"aims: single ≤ 30 µs on the paper-size networks, batch ≥ 1,000,000 rows/s")
    return 0


if __name__ == "__main__":
    sys.exit(main())
