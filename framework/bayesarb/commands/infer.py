"""``bayesarb infer NETWORK [--evidence N=S]... [--soft N=p,q,...]... [--engine NAME] [--json]``:
posterior marginals of every node without hard evidence.

``--json`` prints ``{"engine": NAME, "exact": BOOL, "marginals": {node: {state: p}}}``;
otherwise a readable table. The engine comes from the plugin host, so any installed
engine plugin works.
"""

from __future__ import annotations

import argparse
import json
from typing import Any

from ..bayesnet import load_bayesnet
from ..evidence_cli import parse_evidence
from ..plugins import get_host

__all__ = ["run", "infer"]


def infer(network: str, hard_items: list[str], soft_items: list[str], engine: str = "exact") -> dict[str, Any]:
    """Load, build the engine, query; the result document of ``--json``."""
    model = load_bayesnet(network)
    evidence = parse_evidence(model, hard_items, soft_items)
    item = get_host().get("engine", engine, key_path="--engine")
    built = item.factory(model)
    posteriors = built.posteriors(evidence)
    exact = bool(item.metadata.get("exact", getattr(built, "exact", True)))
    marginals = {
        node.name: {s: float(p) for s, p in zip(node.states, posteriors[node.name])}
        for node in model.nodes
        if node.name not in evidence.hard
    }
    return {"engine": engine, "exact": exact, "marginals": marginals,
            "evidence": {"hard": dict(evidence.hard), "soft": {k: list(v) for k, v in evidence.soft.items()}}}


def run(args: argparse.Namespace) -> int:
    result = infer(args.network, args.evidence, args.soft, args.engine)
    if args.json:
        print(json.dumps({k: result[k] for k in ("engine", "exact", "marginals")}, indent=2))
        return 0
    ev = result["evidence"]
    given = [f"{k}={v}" for k, v in ev["hard"].items()]
    given += [f"{k}~[{', '.join(f'{x:g}' for x in v)}]" for k, v in ev["soft"].items()]
    kind = "exact" if result["exact"] else "approximate"
    print(f"engine: {result['engine']} ({kind})")
    print(f"evidence: {', '.join(given) if given else 'none'}")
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
