"""``bayesarb plugins``: every registered item, its kind, plugin and distribution."""

from __future__ import annotations

import argparse
import json

from ..plugins import get_host


def run(args: argparse.Namespace) -> int:
    host = get_host()
    items = host.all_items()
    if args.json:
        print(json.dumps({
            "items": [i.to_json() for i in items],
            "problems": [{"plugin": p.plugin, "message": p.message} for p in host.problems],
        }, indent=2))
        return 0
    rows = [(i.kind, i.name, i.plugin, i.distribution or "-") for i in items]
    header = ("KIND", "NAME", "PLUGIN", "DISTRIBUTION")
    widths = [max(len(r[c]) for r in rows + [header]) for c in range(4)]
    for r in [header] + rows:
        print("  ".join(v.ljust(w) for v, w in zip(r, widths)).rstrip())
    for p in host.problems:
        print(f"problem: plugin '{p.plugin}': {p.message}")
    return 0
