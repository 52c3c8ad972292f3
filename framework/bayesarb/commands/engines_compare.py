"""``bayesarb engines compare NETWORK``: agreement and timing of every installed engine.

For one network and one evidence set — given with ``--evidence N=S`` / ``--soft N=p,q``,
or ``--random-evidence N`` seeded rows (soft likelihoods on every root, hard evidence on
some other nodes drawn from an ancestral sample, so always possible) — each installed
engine reports:

* ``max_abs_diff``: the largest absolute difference of any marginal from the reference,
  over every row, single queries and the batch (the reference is the ``exact`` engine;
  without it, the enumeration of the joint in :mod:`bayesarb.testing.engine` when the
  network is small enough, else none);
* ``median_latency_us``: median wall time of one ``posteriors`` call (``--repeats``
  calls, cycling over the rows, after one warm-up call that builds and imports);
* ``batch_rows_per_s``: rows per second of ``posteriors_batch`` over the rows (tiled to
  at least 64 rows), median of three runs;
* ``exact``: whether the engine declares itself exact.
"""

from __future__ import annotations

import argparse
import json
import statistics
import time
from collections.abc import Sequence
from typing import Any

import numpy as np

from ..bayesnet import BayesianNetwork, Evidence, EvidenceBatch, load_bayesnet
from ..errors import BayesarbError, EvidenceError
from ..evidence_cli import parse_evidence
from ..plugins import get_host

__all__ = ["run", "compare_engines", "random_evidence_rows"]

MIN_BATCH_ROWS = 64


def random_evidence_rows(model: BayesianNetwork, n_rows: int, seed: int) -> list[Evidence]:
    """``n_rows`` seeded rows with one pattern: soft evidence on every root, hard
    evidence on about a quarter of the other nodes (states from ancestral samples)."""
    from ..testing.engine import sample_assignment

    rng = np.random.default_rng(seed)
    roots = [n.name for n in model.nodes if not n.parents]
    others = [n.name for n in model.nodes if n.parents]
    n_hard = min(len(others), max(1, len(others) // 4)) if others else 0
    hard_nodes = sorted(rng.choice(others, size=n_hard, replace=False).tolist()) if n_hard else []
    rows = []
    for _ in range(n_rows):
        sample = sample_assignment(model, rng)
        hard = {n: model.node(n).states[sample[n]] for n in hard_nodes}
        soft = {n: rng.uniform(0.05, 1.0, size=model.node(n).cardinality).round(4).tolist() for n in roots}
        rows.append(Evidence(hard=hard, soft=soft))
    return rows


def _reference(model: BayesianNetwork, host: Any, rows: Sequence[Evidence]) -> tuple[str | None, list[dict[str, np.ndarray]] | None]:
    if "exact" in host.names("engine"):
        engine = host.create("engine", "exact", model)
        return "exact", [{k: np.asarray(v) for k, v in engine.posteriors(r).items()} for r in rows]
    from ..testing.engine import MAX_JOINT_SIZE, brute_force_posteriors

    if np.prod([n.cardinality for n in model.nodes], dtype=float) <= MAX_JOINT_SIZE:
        return "brute-force enumeration", [brute_force_posteriors(model, r) for r in rows]
    return None, None


def _tile(batch: EvidenceBatch, size: int) -> EvidenceBatch:
    reps = -(-size // batch.size)
    return EvidenceBatch(
        {k: np.tile(np.asarray(v), reps)[:size] for k, v in batch.hard.items()},
        {k: np.tile(np.asarray(v), (reps, 1))[:size] for k, v in batch.soft.items()},
        size,
    )


def _measure(engine: Any, model: BayesianNetwork, rows: Sequence[Evidence], batch: EvidenceBatch,
             reference: list[dict[str, np.ndarray]] | None, repeats: int) -> dict[str, Any]:
    singles = [engine.posteriors(r) for r in rows]  # also the warm-up (imports, builds)
    batched = engine.posteriors_batch(batch)
    diff: float | None = None
    if reference is not None:
        diff = 0.0
        for r, want in enumerate(reference):
            for name, p in want.items():
                diff = max(diff, float(np.max(np.abs(np.asarray(singles[r][name]) - p))),
                           float(np.max(np.abs(np.asarray(batched[name])[r] - p))))
    latencies = []
    for i in range(max(1, repeats)):
        row = rows[i % len(rows)]
        t0 = time.perf_counter()
        engine.posteriors(row)
        latencies.append(time.perf_counter() - t0)
    big = _tile(batch, max(MIN_BATCH_ROWS, batch.size))
    engine.posteriors_batch(big)
    throughputs = []
    for _ in range(3):
        t0 = time.perf_counter()
        engine.posteriors_batch(big)
        throughputs.append(big.size / max(time.perf_counter() - t0, 1e-12))
    return {
        "exact": bool(engine.exact),
        "max_abs_diff": diff,
        "median_latency_us": statistics.median(latencies) * 1e6,
        "batch_rows_per_s": statistics.median(throughputs),
    }


def compare_engines(model: BayesianNetwork, rows: Sequence[Evidence], *, repeats: int = 200,
                    engines: Sequence[str] | None = None) -> dict[str, Any]:
    """Measure every installed engine (or ``engines``) on ``rows``; the JSON document
    without ``network`` and ``seed``."""
    host = get_host()
    rows = list(rows) or [Evidence()]
    batch = model.batch(rows)
    reference_name, reference = _reference(model, host, rows)
    out: dict[str, Any] = {}
    for name in engines if engines is not None else host.names("engine"):
        try:
            engine = host.create("engine", name, model)
            out[name] = _measure(engine, model, rows, batch, reference, repeats)
        except BayesarbError:
            raise
        except Exception as exc:  # one broken engine must not hide the others
            out[name] = {"exact": bool(host.get("engine", name).metadata.get("exact", True)),
                         "max_abs_diff": None, "median_latency_us": None, "batch_rows_per_s": None,
                         "error": f"{type(exc).__name__}: {exc}"}
    return {"reference": reference_name, "engines": out}


def _fmt(value: float | None, spec: str) -> str:
    return "-" if value is None else format(value, spec)


def run(args: argparse.Namespace) -> int:
    model = load_bayesnet(args.network)
    if args.random_evidence < 0:
        raise EvidenceError(f"must be >= 0, got {args.random_evidence}", key_path="--random-evidence")
    if args.repeats < 1:
        raise EvidenceError(f"must be >= 1, got {args.repeats}", key_path="--repeats")
    given = parse_evidence(model, args.evidence, args.soft)
    if args.random_evidence:
        # Given items apply to every random row and override it on the same node.
        rows = [
            Evidence(hard={**{k: v for k, v in r.hard.items() if k not in given.soft}, **given.hard},
                     soft={**{k: v for k, v in r.soft.items() if k not in given.hard}, **given.soft})
            for r in random_evidence_rows(model, args.random_evidence, args.seed)
        ]
    else:
        rows = [given]
    result = compare_engines(model, rows, repeats=args.repeats)
    doc = {"network": model.name, "evidence_rows": len(rows), "seed": args.seed,
           "reference": result["reference"], "engines": result["engines"]}
    if args.json:
        print(json.dumps(doc, indent=2))
        return 0
    print(f"network '{model.name}' ({len(model)} nodes), {len(rows)} evidence row(s), seed {args.seed}; "
          f"differences from: {result['reference'] or 'no reference (network too large, no exact engine)'}")
    header = ("ENGINE", "EXACT", "MAX|DIFF|", "MEDIAN LATENCY (us)", "BATCH (rows/s)")
    table = [header]
    for name, entry in result["engines"].items():
        table.append((name, "yes" if entry["exact"] else "no", _fmt(entry["max_abs_diff"], ".2e"),
                      _fmt(entry["median_latency_us"], ",.1f"), _fmt(entry["batch_rows_per_s"], ",.0f")))
    widths = [max(len(r[c]) for r in table) for c in range(len(header))]
    for r in table:
        print("  ".join(v.ljust(w) if c == 0 else v.rjust(w) for c, (v, w) in enumerate(zip(r, widths))))
    for name, entry in result["engines"].items():
        if "error" in entry:
            print(f"engine '{name}' failed: {entry['error']}")
    return 0
