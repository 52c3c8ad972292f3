"""``bayesarb draw``: a behavior network's links as a PNG (in the style of the paper's
Figure 1(b)) or as Graphviz DOT.

::

    bayesarb draw NETWORK --out FILE.png|FILE.dot [--state P,Q,...]

Modules are boxes; propositions the environment provides (preconditions that are not
goals) and goals are ellipses. Internal links are styled by kind: predecessor (blue,
solid), successor (green, dashed), conflictor (red, dotted, flat head); external links
(sensors into modules, modules into goals) are grey. With ``--state`` the links that
carry activation in that state (Table 1: ρ false / true, source executable) are drawn
strong and the others faded; executable modules are shaded.

matplotlib is imported only when a PNG is written.
"""

from __future__ import annotations

import argparse
from collections.abc import Collection
from pathlib import Path

from ..behaviornet import BehaviorNetworkSpec
from ..errors import InputError
from ..fileio import atomic_write_text, check_output_file
from .spread import load_quietly, parse_state

__all__ = ["run", "to_dot", "draw_png", "LINK_STYLE"]

#: colour, line style and DOT style per link kind
LINK_STYLE: dict[str, tuple[str, str, str]] = {
    "predecessor": ("#1f5fbf", "-", "solid"),
    "successor": ("#2e8b3a", "--", "dashed"),
    "conflictor": ("#c0392b", ":", "dotted"),
    "sensor": ("#7f7f7f", "-", "solid"),
    "goal": ("#7f7f7f", "-", "solid"),
    "protected": ("#8e44ad", "-.", "dashed"),
}


def _q(text: str) -> str:
    return '"' + text.replace("\\", "\\\\").replace('"', '\\"') + '"'


def _active(spec: BehaviorNetworkSpec, state: Collection[str] | None) -> tuple[set, set[str]]:
    if state is None:
        return set(), set()
    executable = {m.name for m in spec.modules if m.executable(state)}
    active = {(k, u, v, j) for k, u, v, j in spec.links.active_links(state, executable)}
    return active, executable


def _environment_props(spec: BehaviorNetworkSpec) -> list[str]:
    pre = {j for m in spec.modules for j in m.preconditions}
    return sorted(pre - set(spec.goals))


def to_dot(spec: BehaviorNetworkSpec, state: Collection[str] | None = None) -> str:
    """The network as a DOT digraph. Module nodes are ``m:NAME`` (boxes), propositions
    ``p:NAME`` (ellipses); every edge carries ``kind`` and ``proposition`` attributes."""
    active, executable = _active(spec, state)
    lines = [f"digraph {_q(spec.name)} {{", "  rankdir=LR;", '  node [fontname="Helvetica"];']
    for module in spec.modules:
        fill = ', style=filled, fillcolor="#ffe9a8"' if module.name in executable else ""
        lines.append(f"  {_q('m:' + module.name)} [shape=box, label={_q(module.name)}{fill}];")
    props = _environment_props(spec)
    for j in props:
        on = ', style=filled, fillcolor="#dfefff"' if state is not None and j in state else ""
        lines.append(f"  {_q('p:' + j)} [shape=ellipse, label={_q(j)}{on}];")
    for g, strength in spec.goals.items():
        lines.append(f"  {_q('p:' + g)} [shape=ellipse, peripheries=2, label={_q(f'{g} ({strength:g})')}];")
    for r in spec.protected_goals:
        if r not in spec.goals and r not in props:
            lines.append(f"  {_q('p:' + r)} [shape=ellipse, style=dashed, label={_q(r)}];")

    def edge(u: str, v: str, kind: str, j: str, label: str, faded: bool) -> None:
        colour, _, style = LINK_STYLE[kind]
        extra = ", arrowhead=tee" if kind == "conflictor" else ""
        if faded:
            colour += "55"
        lines.append(f"  {_q(u)} -> {_q(v)} [kind={kind}, proposition={_q(j)}, label={_q(label)}, "
                     f"color={_q(colour)}, style={style}{extra}];")

    for u, v, d in sorted(spec.links.edges(data=True), key=lambda e: (e[2]["kind"], e[0], e[1], e[2]["proposition"])):
        k, j = d["kind"], d["proposition"]
        edge("m:" + u, "m:" + v, k, j, f"{k[0]}:{j}", state is not None and (k, u, v, j) not in active)
    for j, m in spec.links.sensor_links:
        if j in props:
            edge("p:" + j, "m:" + m, "sensor", j, "", state is not None and j not in state)
    for m, g in spec.links.goal_links:
        edge("m:" + m, "p:" + g, "goal", g, "", False)
    for m, r in spec.links.protected_links:
        edge("m:" + m, "p:" + r, "protected", r, "", False)
    lines.append("}")
    return "\n".join(lines) + "\n"


def _layout(spec: BehaviorNetworkSpec) -> dict[tuple[str, str], tuple[float, float]]:
    """Three columns: environment propositions, modules (file order), goals; each side
    column ordered by the mean height of the modules it touches, to cut crossings."""
    n = len(spec.modules)
    pos: dict[tuple[str, str], tuple[float, float]] = {}
    for i, module in enumerate(spec.modules):
        # a zigzag, so a link between non-neighbours does not run through the box between
        pos[("m", module.name)] = (0.8 * (-1) ** i if n > 2 else 0.0, float(n - 1 - i) * 1.6)
    height = max(1.0, (n - 1) * 1.6)

    def column(names: list[str], touches: dict[str, list[str]], x: float) -> None:
        def centre(j: str) -> float:
            ys = [pos[("m", m)][1] for m in touches.get(j, [])]
            return sum(ys) / len(ys) if ys else 0.0
        ordered = sorted(names, key=lambda j: (-centre(j), j))
        k = len(ordered)
        for r, j in enumerate(ordered):
            y = height / 2 if k == 1 else height * (1 - r / (k - 1))
            pos[("p", j)] = (x, y)

    env = _environment_props(spec)
    users: dict[str, list[str]] = {}
    for j, m in spec.links.sensor_links:
        users.setdefault(j, []).append(m)
    column(env, users, -3.2)
    achievers: dict[str, list[str]] = {}
    for m, g in spec.links.goal_links + spec.links.protected_links:
        achievers.setdefault(g, []).append(m)
    right = list(spec.goals) + [r for r in spec.protected_goals if r not in spec.goals and r not in env]
    column(right, achievers, 3.2)
    return pos


def draw_png(spec: BehaviorNetworkSpec, out: str | Path, state: Collection[str] | None = None) -> None:
    """Render the network to a PNG file (matplotlib, Agg backend)."""
    import matplotlib

    matplotlib.use("Agg", force=False)
    import matplotlib.pyplot as plt
    from matplotlib.lines import Line2D

    active, executable = _active(spec, state)
    pos = _layout(spec)
    n = len(spec.modules)
    fig, ax = plt.subplots(figsize=(11, max(4.0, 1.25 * n + 1.5)))
    ax.set_axis_off()

    def arrow(a: tuple[float, float], b: tuple[float, float], kind: str, rad: float, faded: bool,
              label: str = "") -> None:
        colour, ls, _ = LINK_STYLE[kind]
        style = "-[" if kind == "conflictor" else "-|>"
        ax.annotate("", xy=b, xytext=a, zorder=1,
                    arrowprops=dict(arrowstyle=style, color=colour, ls=ls, lw=1.8 if not faded else 1.0,
                                    alpha=0.25 if faded else 0.95, shrinkA=22, shrinkB=22,
                                    connectionstyle=f"arc3,rad={rad}", mutation_scale=14))
        if label:
            (x1, y1), (x2, y2) = a, b
            mx, my = (x1 + x2) / 2, (y1 + y2) / 2
            dx, dy = x2 - x1, y2 - y1
            # arc3 puts the control point at rad·(dy, −dx) from the midpoint; the curve passes halfway
            ax.text(mx + rad * dy / 2, my - rad * dx / 2, label, fontsize=7, color=colour,
                    ha="center", va="center", alpha=0.35 if faded else 1.0, zorder=3,
                    bbox=dict(boxstyle="round,pad=0.1", fc="white", ec="none", alpha=0.7))

    # internal links: several may join the same two modules, so spread their curvature
    count: dict[frozenset, int] = {}
    edges = sorted(spec.links.edges(data=True), key=lambda e: (e[2]["kind"], e[0], e[1], e[2]["proposition"]))
    for u, v, d in edges:
        k, j = d["kind"], d["proposition"]
        pair = frozenset((u, v))
        c = count.get(pair, 0)
        count[pair] = c + 1
        a, b = pos[("m", u)], pos[("m", v)]
        # alternate sides, measured in the pair's own orientation so u→v and v→u do not overlap
        rad = (0.25 + 0.15 * (c // 2)) * (1 if c % 2 == 0 else -1) * (1 if u < v else -1)
        faded = state is not None and (k, u, v, j) not in active
        arrow(a, b, k, rad, faded, j)
    env = set(_environment_props(spec))
    for j, m in spec.links.sensor_links:
        if j in env:
            arrow(pos[("p", j)], pos[("m", m)], "sensor", 0.0, state is not None and j not in state)
    for m, g in spec.links.goal_links:
        arrow(pos[("m", m)], pos[("p", g)], "goal", 0.0, False)
    for m, r in spec.links.protected_links:
        if ("p", r) in pos:
            arrow(pos[("m", m)], pos[("p", r)], "protected", 0.0, False)

    for module in spec.modules:
        x, y = pos[("m", module.name)]
        fc = "#ffe9a8" if module.name in executable else "white"
        ax.text(x, y, module.name.replace("_", " ").title(), ha="center", va="center", fontsize=10, zorder=4,
                bbox=dict(boxstyle="square,pad=0.5", fc=fc, ec="black", lw=1.4))
    for (kind, j), (x, y) in pos.items():
        if kind != "p":
            continue
        label = j.replace("_", " ").title()
        is_goal = j in spec.goals
        if is_goal:
            label += f"\n(goal {spec.goals[j]:g})"
        fc = "#dfefff" if state is not None and j in state else "white"
        ax.text(x, y, label, ha="center", va="center", fontsize=9, zorder=4,
                bbox=dict(boxstyle="ellipse,pad=0.3", fc=fc, ec="black", lw=2.0 if is_goal else 1.0,
                          ls="--" if j in spec.protected_goals else "-"))
    xs = [p[0] for p in pos.values()]
    ys = [p[1] for p in pos.values()]
    ax.set_xlim(min(xs) - 1.4, max(xs) + 1.4)
    ax.set_ylim(min(ys) - 1.2, max(ys) + 1.2)
    handles = [Line2D([0], [0], color=LINK_STYLE[k][0], ls=LINK_STYLE[k][1], lw=1.8, label=lab) for k, lab in (
        ("predecessor", "predecessor link"), ("successor", "successor link"), ("conflictor", "conflictor link"),
        ("sensor", "sensor / goal link"), ("protected", "protected goal"))]
    ax.legend(handles=handles, loc="lower center", bbox_to_anchor=(0.5, -0.02), ncol=5, fontsize=8, frameon=False)
    title = f"behavior network '{spec.name}'"
    if state is not None:
        title += f" — state {{{', '.join(sorted(state))}}} (faded: inactive links)"
    ax.set_title(title, fontsize=11)
    out = Path(out)
    out.parent.mkdir(parents=True, exist_ok=True)
    tmp = out.with_name(f".{out.name}.tmp.png")
    try:
        fig.savefig(tmp, dpi=110, bbox_inches="tight")
        tmp.replace(out)
    finally:
        plt.close(fig)
        if tmp.exists():
            tmp.unlink()


def run(args: argparse.Namespace) -> int:
    spec = load_quietly(args.network, "draw")
    out = check_output_file(args.out)
    suffix = out.suffix.lower()
    if suffix not in (".png", ".dot", ".gv"):
        raise InputError(f"the output must end in .png or .dot, got {out.name!r}", key_path="--out")
    if spec.source is not None and out.resolve() == Path(spec.source).resolve():
        raise InputError("would overwrite the network being drawn; write the drawing elsewhere",
                         file=out, key_path="--out")
    state = None
    if args.state.strip():
        state, notes = parse_state(args.state, spec)
        for note in notes:
            import sys

            print(f"bayesarb draw: warning: {note}", file=sys.stderr)
    if suffix == ".png":
        draw_png(spec, out, state)
    else:
        atomic_write_text(out, to_dot(spec, state))
    print(f"wrote {out}")
    return 0
