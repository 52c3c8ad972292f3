"""``bayesarb explain``: why the selected behavior won at one tick.

Runs the episode (scenario, seed, arm) up to tick T and prints that tick's record: each
module's activation components, executability, β and whether it reaches θ; the winner
and the reason; the Bayesian posteriors of the effect nodes with their gates; the true
propositions. Without ``--tick`` it stops at the first tick that starts an avoidance (the
robot kit's rule, :meth:`bayesarb.kit.RobotTerms.starts_avoidance`: with the Khepera kit
a turn selected while ``near_obstacle`` holds), else at the episode's last tick.
"""

from __future__ import annotations

import argparse
import json
import math
from collections.abc import Mapping, Sequence
from typing import Any

from .. import experiment
from ..control import Controller
from ..errors import InputError
from ..kit import RobotTerms
from ..plugins import get_host
from ..scenario import load_scenario

__all__ = ["run", "explain_row", "format_explanation", "avoidance_rule"]


class _Reached(Exception):
    """Raised from the tick callback to stop the episode at the tick asked for."""


def avoidance_rule(controller: Any, scenario: Any) -> RobotTerms:
    """The avoidance rule of the run: the controller's (in its module names) or, for
    another kind of arm, the one its perception's kit declares."""
    if isinstance(controller, Controller):
        return controller.avoidance
    return RobotTerms.from_metadata(get_host().get("perception", scenario.controller.perception).metadata)


def _num(x: Any) -> float:
    try:
        return float(x)
    except (TypeError, ValueError):
        return math.nan


def explain_row(row: Mapping[str, Any]) -> dict[str, Any]:
    """The explanation of one trace row (``--json`` prints it, with the run's context)."""
    record = row["record"]
    if record is None:  # an arm without a behavior network: one behavior drives
        running = row.get("running")
        return {"tick": row["tick"], "time": row.get("time"), "pose": row.get("pose"), "selected": running,
                "running": running, "theta": None, "modules": [], "effects": [], "bias": {},
                "propositions": list(row.get("propositions") or []), "evidence": row.get("evidence"),
                "reason": f"no behavior network in this arm: {running} commands every tick."}
    theta = float(record["theta"])
    activation = {m: float(a) for m, a in record["activation"].items()}
    executable = {m: bool(record["executable"].get(m, False)) for m in activation}
    components = record.get("components") or {}
    bias = {m: float(b) for m, b in (row.get("bias") or {}).items()}
    selected = record.get("selected")
    modules = []
    for m, a in activation.items():
        modules.append({
            "name": m,
            "executable": executable[m],
            "activation": a,
            "beta": bias.get(m, 0.0),
            "reaches_theta": executable[m] and a >= theta,
            "winner": m == selected,
            "components": {k: _num(v) for k, v in (components.get(m) or {}).items()},
        })
    return {
        "tick": row["tick"],
        "time": row.get("time"),
        "pose": row.get("pose"),
        "selected": selected,
        "running": row.get("running"),
        "theta": theta,
        "modules": modules,
        "effects": list(row.get("effects") or []),
        "bias": bias,
        "propositions": list(row.get("propositions") or []),
        "evidence": row.get("evidence"),
        "reason": _reason(modules, selected, theta, row.get("running")),
    }


def _reason(modules: Sequence[Mapping[str, Any]], selected: str | None, theta: float, running: str | None) -> str:
    ex = sorted((m for m in modules if m["executable"]), key=lambda m: -m["activation"])
    if selected is None:
        if not ex:
            why = "no module is executable"
        else:
            why = f"no executable module reaches θ = {theta:.3g} (highest: {ex[0]['name']} at {ex[0]['activation']:.3g})"
        keep = f"{running} keeps running" if running else "the robot stands still (nothing selected yet)"
        return f"nothing selected: {why}; θ is lowered to {0.9 * theta:.3g} for the next tick and {keep}."
    win = next(m for m in modules if m["name"] == selected)
    others = [m for m in ex if m["name"] != selected and m["activation"] >= theta]
    text = (f"{selected} won: executable, activation {win['activation']:.4g} ≥ θ = {theta:.3g}")
    if others:
        ru = others[0]
        if abs(ru["activation"] - win["activation"]) <= 1e-9 * max(1.0, abs(win["activation"])):
            text += f", tied with {ru['name']} (ties go to the name that sorts first)"
        else:
            text += f", above the runner-up {ru['name']} ({ru['activation']:.4g})"
    else:
        text += ", the only executable module at or above θ"
    if win["beta"] > 0:
        text += f"; β added {win['beta']:.3g} to it at this tick"
        decayed = {m["name"]: m["components"].get("decayed") for m in modules}
        if all(v is not None and not math.isnan(v) for v in decayed.values()):
            # one-tick counterfactual: the same activations before this tick's β
            alt = [m for m in modules if m["executable"] and decayed[m["name"]] >= theta]
            if not alt:
                text += " (without it no module would reach θ at this tick)"
            else:
                best = min(alt, key=lambda m: (-decayed[m["name"]], m["name"]))["name"]
                text += (" (without it the same module would still win at this tick)" if best == selected
                         else f" (without it {best} would win at this tick)")
    return text + "."


def _fmt(v: Any) -> str:
    if isinstance(v, bool):
        return "yes" if v else "no"
    if isinstance(v, float):
        if math.isnan(v):
            return "-"
        return f"{v:.4g}"
    return str(v)


def _table(header: Sequence[str], rows: Sequence[Sequence[Any]]) -> list[str]:
    cells = [[str(h) for h in header]] + [[_fmt(v) for v in r] for r in rows]
    widths = [max(len(r[c]) for r in cells) for c in range(len(header))]
    out = []
    for k, r in enumerate(cells):
        out.append("  ".join(v.ljust(w) if c == 0 else v.rjust(w) for c, (v, w) in enumerate(zip(r, widths))).rstrip())
        if k == 0:
            out.append("  ".join("-" * w for w in widths))
    return out


def format_explanation(doc: Mapping[str, Any]) -> str:
    """The readable explanation: modules, the reason, effect nodes, β, propositions."""
    lines = [f"{doc['scenario']}: seed {doc['seed']}, {doc['arm']} arm, tick {doc['tick']} "
             f"(t = {_fmt(_num(doc.get('time')))} s, {doc['chosen_by']})"]
    mods = doc["modules"]
    keys: list[str] = []
    for m in mods:
        keys += [k for k in m["components"] if k not in keys]
    lines.append("")
    if not mods:
        lines.append("activation components: none (no behavior network)")
    elif len(mods) <= 6:
        lines.append(f"activation components (θ = {doc['theta']:.4g}):")  # modules as columns: components read top to bottom
        header = ["", *[m["name"] + (" *" if m["winner"] else "") for m in mods]]
        rows = [[k, *[m["components"].get(k, math.nan) for m in mods]] for k in keys]
        if "bias" not in keys:  # a dynamics that does not report β as a component
            rows.append(["β", *[m["beta"] for m in mods]])
        if "activation" not in keys:
            rows.append(["activation", *[m["activation"] for m in mods]])
        rows += [["executable", *[m["executable"] for m in mods]], ["≥ θ", *[m["reaches_theta"] for m in mods]]]
        lines += ["  " + x for x in _table(header, rows)]
    else:
        lines.append(f"activation components (θ = {doc['theta']:.4g}):")
        header = ["module", "exec", "β", "activation", "≥ θ", *keys]
        rows = [[m["name"] + (" *" if m["winner"] else ""), m["executable"], m["beta"], m["activation"],
                 m["reaches_theta"], *[m["components"].get(k, math.nan) for k in keys]] for m in mods]
        lines += ["  " + x for x in _table(header, rows)]
    lines.append("")
    lines.append("why: " + doc["reason"])
    lines.append("")
    if doc["effects"]:
        lines.append("effect nodes (Bayesian posteriors):")
        rows = []
        for e in doc["effects"]:
            post = ", ".join(f"{s} {p:.3f}" for s, p in (e.get("posterior") or {}).items())
            rows.append([e.get("node"), e.get("gate"), e.get("most_probable"), e.get("module") or "-", post])
        lines += ["  " + x for x in _table(["node", "gate", "most probable", "β goes to", "posterior"], rows)]
    elif not doc["bias"] or doc["arm"] == "baseline":
        lines.append(f"effect nodes: none consulted ({doc['arm']} arm, β ≡ 0)")
    else:
        lines.append("effect nodes: none")
    nonzero = {m: b for m, b in doc["bias"].items() if b}
    why_zero = ""
    if doc["bias"] and not nonzero:
        gates = [e.get("gate") for e in (doc.get("effects") or [])]
        why_zero = (" (a gate held, but no effect node's most probable state maps to a module)"
                    if any(gates) else " (no gate held)")
    lines.append("β per module: " + (", ".join(f"{m} {b:.3g}" for m, b in doc["bias"].items()) or "all 0")
                 + why_zero)
    lines.append("true propositions: " + (", ".join(doc["propositions"]) or "none"))
    lines.append(f"running behavior after this tick: {doc.get('running') or 'none'}")
    return "\n".join(lines)


def _describe(rule: RobotTerms) -> str:
    return f"{' or '.join(sorted(rule.avoidance_behaviors))} selected with {rule.obstacle_near}"


def run(args: argparse.Namespace) -> int:
    scenario = load_scenario(args.scenario, args.overrides).with_overrides(**{"controller.engine": args.engine})
    seed = scenario.seed if args.seed is None else int(args.seed)
    from ..arms import check_arms

    check_arms(scenario, [args.arm], option="--arm")
    controller = experiment._default_factory(scenario, args.arm)  # the seam tests replace
    last: dict[str, Any] = {}
    rule = avoidance_rule(controller, scenario)

    def on_tick(row: dict[str, Any]) -> None:
        previous = last.get("row")
        last["row"] = row
        if args.tick is not None:
            if row["tick"] >= args.tick:
                raise _Reached
        elif rule.starts_avoidance(row.get("selected"), previous and previous.get("running"),
                                   row.get("propositions") or ()):
            raise _Reached

    reached = False
    summary = None
    try:
        summary = controller.run(seed, trace=False, on_tick=on_tick).summary
    except _Reached:
        reached = True
    finally:
        close = getattr(controller, "close", None)
        if close is not None:
            close()
    row = last.get("row")
    if row is None:
        raise InputError("the episode produced no tick to explain")
    if args.tick is not None and not reached:
        raise InputError(f"tick {args.tick} is beyond the episode's end: its last tick is {row['tick']} "
                         f"({summary['outcome'] if summary else 'ended'} at {_fmt(_num(row.get('time')))} s)",
                         key_path="--tick")
    chosen = "as asked" if args.tick is not None else (
        "the first avoidance: " + _describe(rule) if reached
        else "no avoidance in this episode: its last tick")
    doc = {"scenario": scenario.name, "seed": seed, "arm": args.arm, "chosen_by": chosen, **explain_row(row)}
    if args.json:
        print(json.dumps(doc, indent=2))
    else:
        print(format_explanation(doc))
    return 0
