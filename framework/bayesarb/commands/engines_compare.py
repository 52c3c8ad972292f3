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

``--engines a,b`` picks the engines (default: every installed one); ``--engine-option
NAME.KEY=VALUE`` passes an option to one engine's factory (checked like a scenario's
``controller.engine_options``); ``--rows N`` is ``--random-evidence N``. Each engine has
a time budget (``--budget SECONDS``, default 60): an engine over it stops where it is,
keeps what was measured, and its entry says under ``"skipped"`` what was left out. A
progress bar on standard error shows which engine runs (``--no-progress`` hides it).
"""

from __future__ import annotations

import argparse
import json
import statistics
import sys
import time
from collections.abc import Callable, Mapping, Sequence
from typing import Any

import numpy as np

from ..bayesnet import BayesianNetwork, Evidence, EvidenceBatch, load_bayesnet
from ..errors import BayesarbError, EvidenceError
from ..evidence_cli import parse_evidence
from ..fileio import parse_name_list
from ..plugins import get_host
from ..temporal import require_static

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


class _Budget:
    """One engine's time budget: ``over()`` once ``seconds`` have passed since the start."""

    def __init__(self, seconds: float) -> None:
        self.seconds = float(seconds)
        self.start = time.perf_counter()

    def over(self) -> bool:
        return time.perf_counter() - self.start > self.seconds


def _measure(engine: Any, model: BayesianNetwork, rows: Sequence[Evidence], batch: EvidenceBatch,
             reference: list[dict[str, np.ndarray]] | None, repeats: int, budget: _Budget | None = None,
             tick: Callable[[int], None] | None = None) -> dict[str, Any]:
    """Agreement, single-query latency and batch throughput of one engine. With a
    ``budget``, the measurement stops once the engine is over it: what was measured is
    kept, the rest is ``None`` and ``"skipped"`` says what was left out."""
    budget = budget or _Budget(float("inf"))
    advance = tick or (lambda n: None)
    singles = []
    for r in rows:  # also the warm-up (imports, builds)
        singles.append(engine.posteriors(r))
        advance(1)
        if budget.over():
            break
    out: dict[str, Any] = {"exact": bool(engine.exact), "max_abs_diff": None, "median_latency_us": None,
                           "batch_rows_per_s": None}
    batched = None
    if len(singles) == len(rows) and not budget.over():
        batched = engine.posteriors_batch(batch)
    advance(1)
    if reference is not None:
        diff = 0.0
        for index, got in enumerate(singles):
            for name, p in reference[index].items():
                diff = max(diff, float(np.max(np.abs(np.asarray(got[name]) - p))))
                if batched is not None:
                    diff = max(diff, float(np.max(np.abs(np.asarray(batched[name])[index] - p))))
        out["max_abs_diff"] = diff
    latencies = []
    for i in range(max(1, repeats)):
        if budget.over():
            break
        row = rows[i % len(rows)]
        t0 = time.perf_counter()
        engine.posteriors(row)
        latencies.append(time.perf_counter() - t0)
        advance(1)
    if latencies:
        out["median_latency_us"] = statistics.median(latencies) * 1e6
    throughputs = []
    if batched is not None and not budget.over():
        big = _tile(batch, max(MIN_BATCH_ROWS, batch.size))
        engine.posteriors_batch(big)
        for _ in range(3):
            if budget.over():
                break
            t0 = time.perf_counter()
            engine.posteriors_batch(big)
            throughputs.append(big.size / max(time.perf_counter() - t0, 1e-12))
    advance(1)
    if throughputs:
        out["batch_rows_per_s"] = statistics.median(throughputs)
    if budget.over():
        done = [f"{len(singles)} of {len(rows)} rows checked"]
        done.append(f"{len(latencies)} of {max(1, repeats)} timed queries")
        done.append("batch timed" if throughputs else "batch not timed")
        out["skipped"] = f"over its {budget.seconds:g} s budget: " + ", ".join(done) + "; the rest skipped"
    return out


def parse_engine_options(items: Sequence[str], engines: Sequence[str]) -> dict[str, dict[str, Any]]:
    """``NAME.KEY=VALUE`` items (VALUE read as YAML) to ``{engine: {key: value}}``."""
    from ..errors import InputError, UnknownNameError
    from ..overrides import parse_value

    out: dict[str, dict[str, Any]] = {}
    for text in items:
        key, sep, raw = text.partition("=")
        name, dot, option = key.strip().partition(".")
        if not sep or not dot or not name or not option:
            raise InputError(f"--engine-option {text!r}: expected NAME.KEY=VALUE, e.g. pomegranate.max_iter=50")
        if name not in engines:
            raise UnknownNameError("engine in --engine-option", name, engines, key_path="--engine-option")
        option = option.strip()
        if option in out.get(name, {}):  # a repeat is a slip, not a change of mind
            raise InputError(f"option '{option}' of engine '{name}' is given twice", key_path="--engine-option")
        out.setdefault(name, {})[option] = parse_value(raw, f"--engine-option {text!r}")
    return out


def compare_engines(model: BayesianNetwork, rows: Sequence[Evidence], *, repeats: int = 200,
                    engines: Sequence[str] | None = None, options: Mapping[str, Mapping[str, Any]] | None = None,
                    budget_s: float | None = None, progress: bool = False) -> dict[str, Any]:
    """Measure every installed engine (or ``engines``) on ``rows``; the JSON document
    without ``network`` and ``seed``. ``options[engine]`` go to that engine's factory
    (an unknown one is an error naming ``--engine-option``); ``budget_s`` is each
    engine's time budget; ``progress`` shows a bar on standard error."""
    host = get_host()
    rows = list(rows) or [Evidence()]
    batch = model.batch(rows)
    names = list(engines) if engines is not None else host.names("engine")
    for name in names:
        host.get("engine", name, key_path="--engines")
    options = options or {}
    reference_name, reference = _reference(model, host, rows)
    out: dict[str, Any] = {}
    steps = len(rows) + max(1, repeats) + 2
    bar = None
    if progress:
        from tqdm import tqdm

        bar = tqdm(total=steps * len(names), desc="engines", unit="query", leave=False, file=sys.stderr)
    try:
        for name in names:
            if bar is not None:
                bar.set_description(f"engine {name}")
            done = 0

            def tick(n: int) -> None:
                nonlocal done
                done += n
                if bar is not None:
                    bar.update(n)

            item = host.get("engine", name)
            engine = item.build(model, options=options.get(name), key_path=f"--engine-option {name}")
            try:
                out[name] = _measure(engine, model, rows, batch, reference, repeats,
                                     None if budget_s is None else _Budget(budget_s), tick)
            except BayesarbError:
                raise
            except Exception as exc:  # one broken engine must not hide the others
                out[name] = {"exact": bool(item.metadata.get("exact", True)),
                             "max_abs_diff": None, "median_latency_us": None, "batch_rows_per_s": None,
                             "error": f"{type(exc).__name__}: {exc}"}
            if bar is not None:
                bar.update(steps - done)  # a skipped rest still counts as done
    finally:
        if bar is not None:
            bar.close()
    return {"reference": reference_name, "engines": out}


def _fmt(value: float | None, spec: str) -> str:
    return "-" if value is None else format(value, spec)


def run(args: argparse.Namespace) -> int:
    model = load_bayesnet(args.network)
    # (its random rows gave evidence on the virtual @next, and the batch refused it naming no file)
    require_static(model, "'engines compare' times static queries and batches of them, and a temporal network's "
                          "ticks depend on each other; filter it with 'bayesarb infer NETWORK --sequence FILE'")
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
    if args.budget <= 0:
        raise EvidenceError(f"must be > 0 seconds, got {args.budget}", key_path="--budget")
    host = get_host()
    if args.engines is None:
        engines = host.names("engine")
    else:
        engines = parse_name_list(args.engines, "--engines", "engine", "exact,pomegranate")
        if not engines:
            raise EvidenceError("must name at least one engine", key_path="--engines")
        for name in engines:
            host.get("engine", name, key_path="--engines")
    options = parse_engine_options(args.engine_option, engines)
    result = compare_engines(model, rows, repeats=args.repeats, engines=engines, options=options,
                             budget_s=args.budget, progress=not args.no_progress and not args.json
                             and sys.stderr.isatty())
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
        if "skipped" in entry:
            print(f"engine '{name}' {entry['skipped']}")
    return 0
