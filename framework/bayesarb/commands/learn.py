"""``bayesarb learn``: fit a Bayesian network's CPTs to logged trials (traces with the
world's ground truth), write the learned network, and optionally compare it with the
starting network on held-out traces. The method is described in
:mod:`bayesarb.learning` and ``docs/learning.md``.
"""

from __future__ import annotations

import argparse
import contextlib
import json
import sys
from collections.abc import Iterator
from pathlib import Path
from typing import Any

import numpy as np
import yaml

from ..bayesnet import BayesianNetwork, load_bayesnet
from ..errors import InputError, UnknownNameError
from ..extends import recording_bases
from ..fileio import atomic_write_text, check_output_file, parse_name_list
from ..learning import Iteration, LearnResult, Prior, learn, log_likelihood
from ..plugins import get_host
from ..resources import resolve_model_path
from ..temporal import require_static
from ..tracedata import TraceData, read_traces, trace_files

__all__ = ["run", "evaluate", "network_text"]

ENGINE = "exact"


@contextlib.contextmanager
def _one_blas_thread() -> Iterator[None]:
    """The engine's batches run in chunks of about a thousand rows, too small for a
    multi-threaded BLAS to pay off; on a shared machine its threads only spin."""
    try:
        from threadpoolctl import threadpool_limits
    except ImportError:  # optional: without it the BLAS keeps its default
        yield
        return
    with threadpool_limits(1):
        yield


def _engine_factory() -> Any:
    item = get_host().get("engine", ENGINE)
    return lambda model: item.factory(model)


def _names(model: BayesianNetwork, raw: str | None, flag: str) -> list[str] | None:
    if raw is None:
        return None
    names = parse_name_list(raw, flag, "node", "rain,wet_grass")  # an empty item or a repeat is a slip
    if not names:
        raise InputError(f"{flag} needs a comma-separated list of node names")
    for n in names:
        if n not in model:
            raise UnknownNameError(f"node in {flag}", n, model.node_names, file=model.source)
    return names


def network_text(result: LearnResult, start: BayesianNetwork, data: TraceData, prior: Prior) -> str:
    """The learned network as YAML, with a header saying where it came from."""
    files = data.files
    seeds = data.seeds
    mean = "the starting network's CPTs (BDe)" if prior.mean == "network" else "uniform (BDeu)"
    if result.em:
        fit = (f"expectation-maximisation, {len(result.iterations)} iteration(s), "
               f"{'converged' if result.converged else 'NOT converged (iteration limit)'}")
    else:
        fit = "maximum a posteriori counts (every learned family observed)"
    header = [
        f"Learned by 'bayesarb learn' from {result.ticks} ticks in {len(files)} trace file(s).",
        f"starting network: {start.source} ('{start.name}')",
        "traces: " + ", ".join(files[:20]) + (f" ... and {len(files) - 20} more" if len(files) > 20 else ""),
        "seeds: " + (", ".join(map(str, seeds[:50])) + (f" ... ({len(seeds)} seeds)" if len(seeds) > 50 else "")
                     if seeds else "not recorded"),
        f"prior: Dirichlet, equivalent sample size {prior.ess:g} ticks, mean {mean}",
        f"fit: {fit}" + ("" if result.log_likelihood is None else
                          f"; log-likelihood {result.log_likelihood:.6g} "
                          f"({result.log_likelihood / max(result.ticks, 1):.6g} per tick)"),
        "learned: " + ", ".join(result.learned),
        "kept: " + (", ".join(result.kept) or "none"),
    ]
    doc = result.model.to_dict()
    desc = (f"Learned from {result.ticks} ticks of {len(files)} trace(s) (seeds "
            f"{', '.join(map(str, seeds[:10])) + (' ...' if len(seeds) > 10 else '') if seeds else 'not recorded'}), "
            f"starting from {start.source}; Dirichlet prior ESS {prior.ess:g} ({prior.mean}).")
    ordered = {"name": doc["name"], "description": desc, "nodes": doc["nodes"]}
    if "effects" in doc:
        ordered["effects"] = doc["effects"]
    body = yaml.safe_dump(ordered, sort_keys=False, default_flow_style=None, width=120)
    return "".join(f"# {line}\n" for line in header) + body


# -- evaluation ------------------------------------------------------------------------


def _not_held_out(data: TraceData, heldout: TraceData) -> list[str]:
    """Warnings for --evaluate traces that are also training traces (the same files) or
    share their seeds: such a comparison favours the learned network."""
    out = []
    trained = {str(Path(f).resolve()) for f in data.files}
    same = [f for f in heldout.files if str(Path(f).resolve()) in trained]
    if same:
        out.append(f"--evaluate: {len(same)} of its {len(heldout.files)} trace file(s) are training traces too "
                   f"(e.g. {same[0]}): the comparison is not on held-out data")
    seeds = sorted(set(data.seeds) & set(heldout.seeds))
    if seeds and not same:
        shown = ", ".join(str(s) for s in seeds[:5]) + (", ..." if len(seeds) > 5 else "")
        out.append(f"--evaluate: its traces share {len(seeds)} seed(s) with the training traces ({shown}): "
                   "if they are of the same scenario, they are the same episodes")
    return out


def evaluate(model: BayesianNetwork, data: TraceData, factory: Any) -> dict[str, Any]:
    """Held-out log-likelihood per tick (of truth and evidence) and, per node with
    truth, how often the most probable state given the perception's evidence is the
    true one, with the confusion table (rows: true state, columns: most probable)."""
    ll = log_likelihood(model, factory, data.learning, where="held-out traces")
    engine = factory(model)
    nodes = data.truth_nodes
    confusion = {n: np.zeros((model.node(n).cardinality,) * 2, dtype=np.int64) for n in nodes}
    for batch, truth in zip(data.perception, data.truth):
        if not batch.size:
            continue
        post = engine.posteriors_batch(batch)
        for n in nodes:
            t = truth.get(n)
            if t is None:
                continue
            ok = t >= 0
            pred = np.argmax(post[n], axis=1)
            np.add.at(confusion[n], (t[ok], pred[ok]), 1)
    out: dict[str, Any] = {"log_likelihood": ll, "log_likelihood_per_tick": ll / max(data.ticks, 1),
                           "accuracy": {}, "confusion": {}}
    for n in nodes:
        c = confusion[n]
        total = int(c.sum())
        out["accuracy"][n] = None if total == 0 else float(np.trace(c)) / total
        out["confusion"][n] = {"states": list(model.node(n).states), "rows": "true state", "columns": "most probable",
                               "matrix": c.tolist()}
    return out


def _format_evaluation(ev: dict[str, Any], names: tuple[str, str]) -> str:
    a, b = ev["networks"][names[0]], ev["networks"][names[1]]
    w = max([len(n) for n in a["accuracy"]] + [26])
    lines = [f"held-out: {ev['ticks']} ticks in {len(ev['files'])} trace file(s)",
             f"{'':<{w}} {'hand-set':>10} {'learned':>10}",
             f"{'log-likelihood per tick':<{w}} {a['log_likelihood_per_tick']:>10.4f} {b['log_likelihood_per_tick']:>10.4f}",
             "most probable state = truth:"]
    for n in a["accuracy"]:
        x, y = a["accuracy"][n], b["accuracy"][n]
        fx = "-" if x is None else f"{100 * x:.1f}%"
        fy = "-" if y is None else f"{100 * y:.1f}%"
        lines.append(f"  {n:<{w - 2}} {fx:>10} {fy:>10}")
    return "\n".join(lines)


# -- the command -----------------------------------------------------------------------


def run(args: argparse.Namespace) -> int:
    with recording_bases() as bases:
        start = load_bayesnet(args.network)
    # (the engine's batch refused it once every trace was read, naming no file)
    require_static(start, "learn counts every tick of the traces as an independent row, and a temporal "
                          "network's ticks depend on each other")
    chosen = _names(start, args.learn, "--learn")
    keep = _names(start, args.keep, "--keep") or []
    names = [n for n in (chosen or start.node_names) if n not in keep]
    if not names:
        raise InputError("--learn/--keep leave no node to learn")
    prior = Prior(float(args.prior), args.prior_mean)
    out = check_output_file(args.out)  # before the traces are read and EM runs
    network_file = resolve_model_path(args.network).resolve()
    for source in (network_file, *bases):  # the learned network must not replace what it started from
        if out.resolve() == source.resolve():
            what = "NETWORK" if source == network_file else f"a file NETWORK extends ({source})"
            raise InputError(f"--out is {what}: the learned network would replace the starting one; "
                             "give another file name", file=out)
    for option, given in (("TRACES", args.traces), ("--evaluate", args.evaluate or [])):
        if any(out.resolve() == f.resolve() for f in trace_files(given)):
            raise InputError(f"--out is one of the {option} trace files: the learned network would overwrite "
                             "that trace; give another file name", file=out)
    data = read_traces(start, args.traces)
    heldout = read_traces(start, args.evaluate) if args.evaluate else None
    factory = _engine_factory()
    quiet = bool(args.json)

    def show(it: Iteration) -> None:
        if not quiet:
            print(f"EM iteration {it.index + 1}: log-likelihood {it.log_likelihood:.6f} "
                  f"({it.log_likelihood / max(data.ticks, 1):.6f} per tick), objective {it.objective:.6f}, "
                  f"{it.seconds:.2f} s", flush=True)

    if not quiet:
        print(f"learning {len(names)} node(s) of '{start.name}' from {data.ticks} ticks in {len(data.files)} "
              f"trace file(s) (ground truth on {', '.join(data.truth_nodes)}); prior: Dirichlet, "
              f"equivalent sample size {prior.ess:g}, mean {prior.mean}", flush=True)
    with _one_blas_thread():
        result = learn(start, data.learning, factory, learn_nodes=names, prior=prior,
                       max_iterations=args.iterations, tolerance=args.tolerance, on_iteration=show)
        evaluation = None
        if heldout is not None:
            evaluation = {"hand_set": evaluate(start, heldout, factory),
                          "learned": evaluate(result.model, heldout, factory)}
    warnings = list(result.warnings)
    if heldout is not None:
        warnings.extend(_not_held_out(data, heldout))
    for n, k in result.unseen_rows.items():
        rows = int(np.prod(start.node(n).cpt.shape[:-1]))
        carried = "the prior carries them" if prior.ess > 0 else "they keep the starting network's values"
        warnings.append(f"node '{n}': {k} of {rows} parent configuration(s) never occur in the traces; {carried}")
    for w in warnings:
        print(f"bayesarb learn: warning: {w}", file=sys.stderr)
    text = network_text(result, start, data, prior)
    try:
        atomic_write_text(out, text)
    except OSError as exc:
        raise InputError(f"cannot write: {exc.strerror or exc}", file=out) from None
    load_bayesnet(out)  # what we wrote must load

    doc: dict[str, Any] = {
        "network": str(args.network), "out": str(out), "ticks": data.ticks, "traces": data.files,
        "seeds": data.seeds, "truth_nodes": data.truth_nodes,
        "prior": {"ess": prior.ess, "mean": prior.mean},
        "learned": result.learned, "kept": result.kept,
        "em": {"used": result.em, "converged": result.converged,
               "iterations": [{"log_likelihood": i.log_likelihood, "objective": i.objective, "seconds": i.seconds}
                              for i in result.iterations]},
        "log_likelihood": result.log_likelihood, "objective": result.objective, "warnings": warnings,
    }
    if heldout is not None:
        doc["evaluation"] = {"ticks": heldout.ticks, "files": heldout.files, "seeds": heldout.seeds,
                             "networks": evaluation}
    if args.json:
        print(json.dumps(doc, indent=2))
    else:
        how = (f"EM, {len(result.iterations)} iteration(s)" + ("" if result.converged else ", iteration limit reached")
               if result.em else "counts (fully observed)")
        if result.log_likelihood is None:
            print(how)
        else:
            print(f"{how}: log-likelihood {result.log_likelihood:.6f} "
                  f"({result.log_likelihood / max(data.ticks, 1):.6f} per tick)")
        print(f"wrote {out}")
        if heldout is not None:
            print(_format_evaluation(doc["evaluation"], ("hand_set", "learned")))
    return 0
