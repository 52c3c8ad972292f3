"""``bayesarb plugins``: every registered item, its kind, plugin and distribution.

``--hooks`` lists every hook a plugin can implement instead: its signature, one line of
documentation, the typed ``register`` protocol and what the factory is called with.
"""

from __future__ import annotations

import argparse
import json

from ..errors import printable
from ..plugins import get_host


def _hooks(as_json: bool) -> int:
    from ..hookspecs import hook_reference

    hooks = hook_reference()
    if as_json:
        print(json.dumps({"hooks": hooks}, indent=2))
        return 0
    for h in hooks:
        print(h["signature"])
        print(f"    {h['doc']}")
        print(f"    register: {h['register']}; factory: {h['factory']}")
    print("\nImplement one in your plugin with @bayesarb.hookimpl; start one with: bayesarb new-plugin NAME --kind KIND")
    return 0


def run(args: argparse.Namespace) -> int:
    if getattr(args, "hooks", False):
        return _hooks(args.json)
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
        print(printable(f"problem: plugin '{p.plugin}': {p.message}"))
    return 0
