"""Inference backends side by side, in one run and on the same models.

Engines: our ``exact`` engine (the baseline of every ratio; it answers through its
compiled circuit where the evidence pattern has one), the same engine with
``compiled=False`` (``exact JT``: its junction-tree path, the engine as it was before
the circuit), our ``pomegranate`` engine (loopy belief propagation), pgmpy's
``VariableElimination`` and pyAgrum's ``LazyPropagation``. pgmpy and pyAgrum come with the optional ``bench`` extra::

    .venv/bin/pip install pgmpy pyagrum        # or: pip install -e '.[bench]'
    .venv/bin/python benchmarks/bench_engines.py [--repeats 200] [--batch 256] [--seed 0]

A missing peer is skipped with a note. Models: the paper-size network
(``bayesarb:paper_bayes`` (``framework/bayesarb/models/paper_bayes.yaml``) when present, else one built here: eight
soft-evidence roots distance0..7 [near, far] and 2-4 states elsewhere), the paper-size
example ``scenarios/examples/avoid_moving_obstacles.yaml`` ("example") and random
networks of 20, 50 and 100 nodes (each node has 1-3 parents among the six nodes before
it, 2-4 states). Evidence rows: on the paper-size networks soft likelihoods on
distance0..7 and hard evidence on every other root; on the random ones soft
likelihoods on the roots and hard evidence on two other nodes; hard evidence is drawn
from an ancestral sample (so always possible).

Printed per model and engine: the median single-query latency (all marginals for one
evidence row), the batch throughput (rows/s of ``posteriors_batch`` on an
``EvidenceBatch`` built beforehand; building it from the ``Evidence`` rows is timed
apart and printed below the table; pgmpy and pyAgrum have no batch call, so theirs is a
loop of single queries), both as ratios to our exact engine, and the largest absolute
difference of any marginal from our exact engine — the peers are an independent check
of our numbers. BLAS runs on one thread (one core) unless ``OPENBLAS_NUM_THREADS`` says
otherwise.
"""

from __future__ import annotations

import os

for _var in ("OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ.setdefault(_var, "1")  # one core, before numpy loads

import argparse  # noqa: E402
import logging  # noqa: E402
import statistics  # noqa: E402
import sys  # noqa: E402
import time  # noqa: E402
import warnings  # noqa: E402
from collections.abc import Callable, Sequence  # noqa: E402
from pathlib import Path  # noqa: E402
from typing import Any  # noqa: E402

import numpy as np  # noqa: E402

from bayesarb.bayesnet import BayesianNetwork, Evidence, bayesnet_from_dict, load_bayesnet  # noqa: E402
from bayesarb.plugins import get_host  # noqa: E402
from bayesarb.testing.engine import sample_assignment  # noqa: E402

ROOT = Path(__file__).resolve().parents[1]
PAPER = ROOT / "framework" / "bayesarb" / "models" / "paper_bayes.yaml"
EXAMPLE = ROOT / "scenarios" / "examples" / "avoid_moving_obstacles.yaml"

Posteriors = dict[str, np.ndarray]


# -- models and evidence --------------------------------------------------------------------


def _cpt(rng: np.random.Generator, parent_cards: Sequence[int], k: int) -> list[Any]:
    rows = rng.dirichlet(np.ones(k), size=tuple(parent_cards) or None)
    rows = np.maximum(rows, 0.01)
    return (rows / rows.sum(axis=-1, keepdims=True)).tolist()


def built_paper_network(rng: np.random.Generator) -> BayesianNetwork:
    """A paper-size network when the shipped one is absent (~20 nodes)."""
    nodes: list[dict[str, Any]] = [
        {"name": f"distance{i}", "states": ["near", "far"], "cpt": [0.5, 0.5]} for i in range(8)
    ]
    nodes.append({"name": "distance_of_obstacles", "states": ["approach", "go_away"], "cpt": [0.5, 0.5]})
    nodes.append({"name": "previous_behavior", "states": ["straight", "left", "right", "light"], "cpt": [0.25] * 4})
    for side, sensors in (("left", [0, 1]), ("front", [2, 3]), ("right", [4, 5]), ("rear", [6, 7])):
        parents = [f"distance{i}" for i in sensors] + ["distance_of_obstacles"]
        nodes.append({"name": f"{side}_object", "states": ["to_front", "side", "to_rear", "none"],
                      "parents": parents, "cpt": _cpt(rng, [2] * len(parents), 4)})
    nodes.append({"name": "position_of_obstacles", "states": ["left", "front", "right", "rear", "none"],
                  "parents": ["left_object", "front_object", "right_object", "rear_object"],
                  "cpt": _cpt(rng, [4, 4, 4, 4], 5)})
    for effect, parents in (("left_turn", ["position_of_obstacles", "previous_behavior"]),
                            ("right_turn", ["position_of_obstacles", "previous_behavior"]),
                            ("go_ahead", ["position_of_obstacles"]),
                            ("follow_light", ["go_ahead", "previous_behavior"])):
        cards = [5 if p == "position_of_obstacles" else 4 if p == "previous_behavior" else 2 for p in parents]
        nodes.append({"name": effect, "states": ["yes", "no"], "parents": parents, "cpt": _cpt(rng, cards, 2)})
    return bayesnet_from_dict({"name": "paper-size (built)", "nodes": nodes})


def random_network(rng: np.random.Generator, n_nodes: int) -> BayesianNetwork:
    """Each node has 1-3 parents among the six before it (the first has none), 2-4 states."""
    cards = rng.integers(2, 5, size=n_nodes).tolist()
    nodes = []
    for i in range(n_nodes):
        window = list(range(max(0, i - 6), i))
        k = min(len(window), int(rng.integers(1, 4))) if i and rng.random() > 0.1 else 0
        parents = sorted(rng.choice(window, size=k, replace=False).tolist()) if k else []
        nodes.append({"name": f"v{i}", "states": [f"s{j}" for j in range(cards[i])],
                      "parents": [f"v{p}" for p in parents],
                      "cpt": _cpt(rng, [cards[p] for p in parents], cards[i])})
    return bayesnet_from_dict({"name": f"random{n_nodes}", "nodes": nodes})


def evidence_rows(model: BayesianNetwork, rng: np.random.Generator, n_rows: int) -> list[Evidence]:
    """Soft evidence on the roots (at most 13), hard on one or two other nodes; on the
    paper-size networks soft on distance0..7 and hard on every other root."""
    roots = [n.name for n in model.nodes if not n.parents]
    dist = [f"distance{i}" for i in range(8)]
    if set(dist) <= set(roots):
        hard_nodes = [r for r in roots if r not in dist]
        roots = dist
    else:
        others = [n.name for n in model.nodes if n.parents]
        hard_nodes = sorted(rng.choice(others, size=min(2, len(others)), replace=False).tolist())
    soft_nodes = roots[:13]
    rows = []
    for _ in range(n_rows):
        sample = sample_assignment(model, rng)
        rows.append(Evidence(
            hard={n: model.node(n).states[sample[n]] for n in hard_nodes},
            soft={n: rng.uniform(0.05, 1.0, model.node(n).cardinality).tolist() for n in soft_nodes},
        ))
    return rows


# -- engines under test -----------------------------------------------------------------------


class Runner:
    """One engine on one model: ``single(row)`` and ``batch(rows)`` give posteriors."""

    name = ""
    has_batch = True

    def single(self, row: Evidence) -> Posteriors:
        raise NotImplementedError

    def prepare(self, rows: Sequence[Evidence]) -> Any:
        """The batch call's input (built outside the timed batch)."""
        return rows

    def batch(self, prepared: Any) -> Any:
        return [self.single(r) for r in prepared]


class OurEngine(Runner):
    def __init__(self, name: str, model: BayesianNetwork, label: str = "", **options: Any) -> None:
        self.name = label or name
        self.model = model
        self.engine = get_host().create("engine", name, model, **options)

    def single(self, row: Evidence) -> Posteriors:
        return self.engine.posteriors(row)

    def prepare(self, rows: Sequence[Evidence]) -> Any:
        return self.model.batch(rows)

    def batch(self, prepared: Any) -> Any:
        return self.engine.posteriors_batch(prepared)


class PgmpyVE(Runner):
    name = "pgmpy VE"
    has_batch = False

    def __init__(self, model: BayesianNetwork) -> None:
        from pgmpy.factors.discrete import TabularCPD
        from pgmpy.inference import VariableElimination
        from pgmpy.models import DiscreteBayesianNetwork

        self.TabularCPD = TabularCPD
        self.model = model
        net = DiscreteBayesianNetwork()
        net.add_nodes_from(model.node_names)
        net.add_edges_from((p, n.name) for n in model.nodes for p in n.parents)
        for n in model.nodes:
            k = n.cardinality
            # pgmpy: one column per parent configuration, the last parent varying fastest.
            values = np.asarray(n.cpt).reshape(-1, k).T
            net.add_cpds(TabularCPD(n.name, k, values, evidence=list(n.parents) or None,
                                    evidence_card=[model.node(p).cardinality for p in n.parents] or None))
        self.infer = VariableElimination(net)

    def single(self, row: Evidence) -> Posteriors:
        hard = {n: self.model.node(n).states.index(s) for n, s in row.hard.items()}
        virtual = []
        for n, like in row.soft.items():
            like = np.asarray(like, dtype=float)
            virtual.append(self.TabularCPD(n, len(like), (like / like.sum()).reshape(-1, 1)))
        # One query per node: pgmpy's joint=False builds the joint of all the query
        # variables first, which is exponential in their number.
        out = {}
        for n in self.model.node_names:
            if n in hard:
                continue
            factor = self.infer.query([n], evidence=hard or None, virtual_evidence=virtual or None,
                                      show_progress=False)
            out[n] = np.asarray(factor.values, dtype=float)
        for n, k in hard.items():
            out[n] = np.eye(self.model.node(n).cardinality)[k]
        return out


class PyAgrumLazy(Runner):
    name = "pyAgrum LP"
    has_batch = False

    def __init__(self, model: BayesianNetwork) -> None:
        import pyagrum as gum

        self.model = model
        bn = gum.BayesNet(model.name)
        for n in model.nodes:
            bn.add(gum.LabelizedVariable(n.name, n.name, list(n.states)))
        for n in model.nodes:
            for p in n.parents:
                bn.addArc(p, n.name)
        for n in model.nodes:
            cpt = np.asarray(n.cpt)
            table = bn.cpt(n.name)
            if not n.parents:
                table.fillWith(cpt.tolist())
                continue
            for idx in np.ndindex(*cpt.shape[:-1]):
                table[dict(zip(n.parents, map(int, idx)))] = cpt[idx].tolist()
        self.bn = bn
        self.ie = gum.LazyPropagation(bn)

    def single(self, row: Evidence) -> Posteriors:
        ie = self.ie
        ie.eraseAllEvidence()
        evidence: dict[str, Any] = {n: list(map(float, v)) for n, v in row.soft.items()}
        evidence.update(row.hard)
        ie.setEvidence(evidence)
        ie.makeInference()
        return {n: np.asarray(ie.posterior(n).toarray(), dtype=float) for n in self.model.node_names}


def make_runners(model: BayesianNetwork, notes: list[str]) -> list[Runner]:
    runners: list[Runner] = []
    names = get_host().names("engine")
    for name in ("exact", "pomegranate"):
        if name in names:
            runners.append(OurEngine(name, model))
            if name == "exact":
                runners.append(OurEngine(name, model, "exact JT", compiled=False))
        else:
            notes.append(f"engine '{name}' is not installed: skipped")
    for label, cls, module in (("pgmpy", PgmpyVE, "pgmpy"), ("pyAgrum", PyAgrumLazy, "pyagrum")):
        try:
            __import__(module)
        except ImportError:
            note = f"{label} is not installed (pip install pgmpy pyagrum): skipped"
            if note not in notes:
                notes.append(note)
            continue
        runners.append(cls(model))
    return runners


# -- timing -----------------------------------------------------------------------------------


def median_latency(fn: Callable[[Evidence], Any], rows: Sequence[Evidence], repeats: int, budget_s: float) -> float:
    for r in rows[:2]:
        fn(r)  # warm-up: imports, model builds, compiled plans
    times = []
    start = time.perf_counter()
    for i in range(repeats):
        t0 = time.perf_counter()
        fn(rows[i % len(rows)])
        times.append(time.perf_counter() - t0)
        if i >= 4 and time.perf_counter() - start > budget_s:
            break
    return statistics.median(times)


def batch_throughput(runner: Runner, rows: Sequence[Evidence], budget_s: float) -> tuple[float, int]:
    if runner.has_batch:
        prepared = runner.prepare(rows)
        runner.batch(prepared)
        times = []
        for _ in range(7):
            t0 = time.perf_counter()
            runner.batch(prepared)
            times.append(time.perf_counter() - t0)
        return len(rows) / statistics.median(times), len(rows)
    # No batch call: a loop of single queries, as many rows as fit in the budget.
    done, t0 = 0, time.perf_counter()
    for r in rows:
        runner.single(r)
        done += 1
        if time.perf_counter() - t0 > budget_s:
            break
    return done / (time.perf_counter() - t0), done


def max_diff(a: Posteriors, b: Posteriors) -> float:
    return max(float(np.max(np.abs(np.asarray(a[k]) - np.asarray(b[k])))) for k in b)


def bench_model(label: str, model: BayesianNetwork, rng: np.random.Generator, args: argparse.Namespace,
                notes: list[str]) -> list[dict[str, Any]]:
    rows = evidence_rows(model, rng, max(args.batch, 32))
    check_rows = rows[: args.check_rows]
    runners = make_runners(model, notes)
    results = []
    reference: list[Posteriors] | None = None
    for runner in runners:
        answers = [runner.single(r) for r in check_rows]
        if runner.name == "exact":
            reference = answers
        single = median_latency(runner.single, rows, args.repeats, args.budget)
        rate, n_rows = batch_throughput(runner, rows[: args.batch], args.budget)
        diff = None if reference is None else max(max_diff(a, b) for a, b in zip(answers, reference))
        results.append({"model": label, "nodes": len(model), "engine": runner.name, "single_s": single,
                        "rows_per_s": rate, "batch_rows": n_rows, "batched": runner.has_batch, "diff": diff})
    return results


def print_table(results: list[dict[str, Any]]) -> None:
    header = ("model", "nodes", "engine", "single median", "x exact", "batch rows/s", "exact / it", "max|diff| vs exact")
    lines = [header]
    by_model: dict[str, dict[str, Any]] = {}
    for r in results:
        by_model.setdefault(r["model"], {})[r["engine"]] = r
    for r in results:
        base = by_model[r["model"]].get("exact")
        ratio = f"{r['single_s'] / base['single_s']:.1f}x" if base else "-"
        bratio = f"{base['rows_per_s'] / r['rows_per_s']:.1f}x" if base else "-"
        spec = ",.0f" if r["rows_per_s"] >= 10 else ".2f"
        rate = format(r["rows_per_s"], spec) + ("" if r["batched"] else " (loop)")
        diff = "-" if r["diff"] is None or r["engine"] == "exact" else f"{r['diff']:.1e}"
        lines.append((r["model"], str(r["nodes"]), r["engine"], f"{r['single_s'] * 1e6:,.0f} us", ratio,
                      rate, bratio, diff))
    widths = [max(len(line[c]) for line in lines) for c in range(len(header))]
    for line in lines:
        print("  ".join(v.ljust(w) if c in (0, 2) else v.rjust(w) for c, (v, w) in enumerate(zip(line, widths))))


def main(argv: Sequence[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--repeats", type=int, default=200, help="single queries timed per engine (at most)")
    parser.add_argument("--batch", type=int, default=256, help="rows per batch")
    parser.add_argument("--budget", type=float, default=3.0, help="seconds at most per timing loop")
    parser.add_argument("--check-rows", type=int, default=20, help="rows compared with the exact engine")
    parser.add_argument("--sizes", default="20,50,100", help="random network sizes")
    parser.add_argument("--seed", type=int, default=0)
    args = parser.parse_args(argv)
    logging.disable(logging.WARNING)  # pgmpy logs every query
    warnings.simplefilter("ignore")
    rng = np.random.default_rng(args.seed)
    notes: list[str] = []
    models = [("paper", load_bayesnet(PAPER) if PAPER.exists() else built_paper_network(rng))]
    if not PAPER.exists():
        notes.append(f"{PAPER.relative_to(ROOT)} not found: the paper-size network is built in this script")
    if EXAMPLE.exists():
        models.append(("example", load_bayesnet(EXAMPLE)))
    models += [(f"random{n}", random_network(rng, int(n))) for n in args.sizes.split(",") if n]
    load = ", ".join(f"{x:.1f}" for x in os.getloadavg()) if hasattr(os, "getloadavg") else "?"
    print(f"python {sys.version.split()[0]}, numpy {np.__version__}, {os.cpu_count()} cores, load average {load}; "
          f"BLAS threads {os.environ['OPENBLAS_NUM_THREADS']}; repeats {args.repeats}, batch {args.batch}, seed {args.seed}")
    results = []
    for label, model in models:
        results += bench_model(label, model, rng, args, notes)
    print_table(results)
    for label, model in models:
        rows = evidence_rows(model, np.random.default_rng(args.seed), args.batch)
        times = []
        for _ in range(5):
            t0 = time.perf_counter()
            model.batch(rows)
            times.append(time.perf_counter() - t0)
        t = statistics.median(times)
        print(f"{label}: building the EvidenceBatch of {args.batch} Evidence rows (not in the batch column): "
              f"{t * 1e6:,.0f} us, {args.batch / t:,.0f} rows/s")
    for note in notes:
        print("note:", note)
    paper = {r["engine"]: r for r in results if r["model"] == "paper"}
    if "exact" in paper:
        base = paper["exact"]["single_s"]
        if "pgmpy VE" in paper:
            ratio = paper["pgmpy VE"]["single_s"] / base
            print(f"paper network: exact is {ratio:.1f}x faster than pgmpy VE on a single query "
                  f"(aim >= 10x: {'met' if ratio >= 10 else 'NOT met'})")
        if "pyAgrum LP" in paper:
            ratio = base / paper["pyAgrum LP"]["single_s"]
            print(f"paper network: exact takes {ratio:.3f}x pyAgrum LazyPropagation's time on a single query "
                  f"(aim <= 0.03x: {'met' if ratio <= 0.03 else 'NOT met'})")
        if "exact JT" in paper:
            print(f"paper network: the compiled circuit takes {base / paper['exact JT']['single_s']:.2f}x the "
                  f"junction tree's time on a single query, "
                  f"{paper['exact']['rows_per_s'] / paper['exact JT']['rows_per_s']:.1f}x its batch rate")
    return 0


if __name__ == "__main__":
    sys.exit(main())
