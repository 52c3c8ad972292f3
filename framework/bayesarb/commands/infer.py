"""``bayesarb infer NETWORK [--evidence N=S]... [--soft N=p,q,...]... [--sequence FILE] [--engine NAME] [--json]``:
posterior marginals of every node without hard evidence.

``--json`` prints ``{"engine": NAME, "exact": BOOL, "marginals": {node: {state: p}}}``;
otherwise a readable table. The engine comes from the plugin host, so any installed
engine plugin works.

``--sequence FILE`` reads a YAML list of evidence rows, one per tick (``NODE: STATE`` is
hard evidence, ``NODE: [p, q, ...]`` soft): a temporal network (:mod:`bayesarb.temporal`)
is filtered through them from its initial distributions, a static one answers each row
on its own. ``--json`` then prints ``{"engine", "exact", "temporal", "ticks":
[{"tick", "evidence", "marginals"}]}``; the table has one column per tick.
"""

from __future__ import annotations

import argparse
import json
from collections.abc import Mapping
from typing import Any

from ..bayesnet import BayesianNetwork, Evidence, load_bayesnet
from ..errors import EvidenceError, InputError, quote_hint
from ..evidence_cli import parse_evidence
from ..fileio import load_yaml
from ..limits import check_limit
from ..plugins import get_host

__all__ = ["run", "infer", "infer_sequence", "load_sequence"]


def _marginals(model: BayesianNetwork, posteriors: Mapping[str, Any], evidence: Evidence) -> dict[str, dict[str, float]]:
    return {
        node.name: {s: float(p) for s, p in zip(node.states, posteriors[node.name])}
        for node in model.slice_nodes
        if node.name not in evidence.hard
    }


def _build(model: BayesianNetwork, engine: str) -> tuple[Any, bool]:
    item = get_host().get("engine", engine, key_path="--engine")
    built = item.factory(model)
    return built, bool(item.metadata.get("exact", getattr(built, "exact", True)))


def _query(built: Any, model: BayesianNetwork, evidence: Evidence, file: object = None,
           key_path: str | None = None) -> Any:
    """``built.posteriors(evidence)``; evidence the engine refuses (of probability zero,
    say) is bad input at ``file`` and ``key_path`` -- the network file by default, a
    sequence's file and row -- whichever engine raised it, and with whatever it named."""
    try:
        return built.posteriors(evidence)
    except EvidenceError as exc:
        problem = exc.problem
        if key_path is not None and model.temporal is not None and key_path != "[0]":
            problem += " (given the rows before it: the network is temporal)"
        raise type(exc)(problem, file=file or exc.file or model.source,
                        key_path=key_path if key_path is not None else exc.key_path) from None


def infer(network: str, hard_items: list[str], soft_items: list[str], engine: str = "exact") -> dict[str, Any]:
    """Load, build the engine, query; the result document of ``--json``."""
    model = load_bayesnet(network)
    evidence = parse_evidence(model, hard_items, soft_items)
    built, exact = _build(model, engine)
    built.reset()
    posteriors = _query(built, model, evidence)
    return {"engine": engine, "exact": exact, "marginals": _marginals(model, posteriors, evidence),
            "evidence": {"hard": dict(evidence.hard), "soft": {k: list(v) for k, v in evidence.soft.items()}}}


def read_sequence_rows(path: str) -> list[Mapping[str, Any]]:
    """The rows of an evidence sequence file, checked for shape alone (what ``validate``
    can check without a network): a non-empty YAML list of mappings (an empty row is
    ``{}``), each value a state name or a list of likelihoods."""
    doc = load_yaml(path, InputError)
    if doc is None:
        raise InputError("the file is empty; an evidence sequence is a list of rows (one mapping per tick)",
                         file=path)
    if not isinstance(doc, list):
        raise InputError(f"an evidence sequence must be a list of rows (one mapping per tick), got "
                         f"{type(doc).__name__}", file=path)
    if not doc:
        raise InputError("the evidence sequence is empty", file=path)
    check_limit("evidence sequence rows", len(doc), what="the number of rows", file=path)
    rows: list[Mapping[str, Any]] = []
    for i, raw in enumerate(doc):
        raw = raw or {}
        if not isinstance(raw, Mapping):
            raise InputError(f"a row must map nodes to a state or to likelihoods, got {type(raw).__name__}",
                             file=path, key_path=f"[{i}]")
        for node, value in raw.items():
            if not isinstance(value, (list, str)):
                raise EvidenceError(f"must be a state name or a list of likelihoods, got {value!r}"
                                    f"{quote_hint(value)}", file=path, key_path=f"[{i}].{node}")
        rows.append(raw)
    return rows


def load_sequence(model: BayesianNetwork, path: str) -> list[Evidence]:
    """Evidence rows from a YAML list (``NODE: STATE`` hard, ``NODE: [p, ...]`` soft),
    each checked against ``model``; errors name the file and ``[row].NODE``."""
    names = [n.name for n in model.slice_nodes]
    rows: list[Evidence] = []
    for i, raw in enumerate(read_sequence_rows(path)):
        hard: dict[str, str] = {}
        soft: dict[str, Any] = {}
        for node, value in raw.items():
            where = f"[{i}].{node}"
            if node not in names:
                from ..errors import UnknownNameError
                raise UnknownNameError("evidence node", str(node), names, file=path, key_path=where)
            try:
                if isinstance(value, list):
                    soft[node] = model.check_likelihood(node, value).tolist()
                else:
                    model.state_index(node, value)
                    hard[node] = value
            except InputError as exc:
                raise EvidenceError(exc.problem, file=path,
                                    key_path=where) from None
        rows.append(Evidence(hard=hard, soft=soft))
    return rows


def infer_sequence(network: str, sequence: str, engine: str = "exact") -> dict[str, Any]:
    """Filter (temporal network) or answer row by row (static one); the ``--json`` document."""
    model = load_bayesnet(network)
    rows = load_sequence(model, sequence)
    built, exact = _build(model, engine)
    built.reset()
    ticks = []
    for t, ev in enumerate(rows):
        post = _query(built, model, ev, sequence, f"[{t}]")
        ticks.append({"tick": t, "evidence": {"hard": dict(ev.hard), "soft": {k: list(v) for k, v in ev.soft.items()}},
                      "marginals": _marginals(model, post, ev)})
    return {"engine": engine, "exact": exact, "temporal": model.temporal is not None, "ticks": ticks}


def _describe(ev: Mapping[str, Any]) -> str:
    given = [f"{k}={v}" for k, v in ev["hard"].items()]
    given += [f"{k}~[{', '.join(f'{x:g}' for x in v)}]" for k, v in ev["soft"].items()]
    return ", ".join(given) if given else "none"


def _run_sequence(args: argparse.Namespace) -> int:
    result = infer_sequence(args.network, args.sequence, args.engine)
    if args.json:
        print(json.dumps({k: result[k] for k in ("engine", "exact", "temporal", "ticks")}, indent=2))
        return 0
    kind = "exact" if result["exact"] else "approximate"
    how = "filtered (temporal network)" if result["temporal"] else "each row on its own (static network)"
    print(f"engine: {result['engine']} ({kind}); {len(result['ticks'])} ticks, {how}")
    for tick in result["ticks"]:
        print(f"tick {tick['tick']}: evidence {_describe(tick['evidence'])}")
    rows: dict[tuple[str, str], list[str]] = {}
    for t, tick in enumerate(result["ticks"]):
        for node, dist in tick["marginals"].items():
            for state, p in dist.items():
                rows.setdefault((node, state), ["     -"] * len(result["ticks"]))[t] = f"{p:6.4f}"
    w_node = max([len("NODE")] + [len(n) for n, _ in rows])
    w_state = max([len("STATE")] + [len(s) for _, s in rows])
    print(f"{'NODE':<{w_node}}  {'STATE':<{w_state}}  " + "  ".join(f"{'t' + str(t):>6}" for t in range(len(result["ticks"]))))
    last = None
    for (node, state), cells in rows.items():
        print(f"{node if node != last else '':<{w_node}}  {state:<{w_state}}  " + "  ".join(cells))
        last = node
    return 0


def run(args: argparse.Namespace) -> int:
    if getattr(args, "sequence", None):
        if args.evidence or args.soft:
            raise InputError("give the evidence either with --evidence/--soft (one query) or in --sequence "
                             "(one row per tick), not both", key_path="--sequence")
        return _run_sequence(args)
    result = infer(args.network, args.evidence, args.soft, args.engine)
    if args.json:
        print(json.dumps({k: result[k] for k in ("engine", "exact", "marginals")}, indent=2))
        return 0
    print(f"engine: {result['engine']} ({'exact' if result['exact'] else 'approximate'})")
    print(f"evidence: {_describe(result['evidence'])}")
    marginals = result["marginals"]
    if not marginals:
        print("every node has hard evidence")
        return 0
    w_node = max(len("NODE"), *(len(n) for n in marginals))
    w_state = max(len("STATE"), *(len(s) for m in marginals.values() for s in m))
    print(f"{'NODE':<{w_node}}  {'STATE':<{w_state}}  {'P':>8}")
    for node, dist in marginals.items():
        for i, (state, p) in enumerate(dist.items()):
            bar = "#" * int(round(p * 20))
            print(f"{node if i == 0 else '':<{w_node}}  {state:<{w_state}}  {p:8.4f}  {bar}")
    return 0
