"""PNG counterparts of the paper's Figures 2–5, from a ``bayesarb compare --out`` folder.

``fig2_success.png``          success-rate bars with 95% Wilson intervals (dark bar: proposed)
``fig3_behaviors_angles.png`` behavior sequence and heading over time, both arms, same start
                              (solid: baseline, dashed: proposed)
``fig4_trajectory.png``       trajectories of the robot and the moving obstacles, with walls,
                              cylinders and the goal, avoidance events circled; beside it the
                              behavior over time with the same events
``fig5_same_direction.png``   trajectory and behavior sequence of each same-direction case
                              (results folders of ``compare`` on the analysis scenarios)

matplotlib is imported inside the functions that draw (``bayesarb --help`` stays fast), and
only its object API is used (``Figure`` with the Agg canvas): no pyplot state, no display.
"""

from __future__ import annotations

import functools
import json
import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from .errors import InputError
from .kit import NO_TERMS, RobotTerms, terms_of
from .fileio import check_output_dir, read_text, results_incomplete
from .scenario import segment_distance

__all__ = [
    "PAPER_REFERENCE",
    "ResultsFolder",
    "Scene",
    "load_results",
    "avoidance_events",
    "nearest_obstacle",
    "behavior_series",
    "plot_success",
    "plot_behaviors_angles",
    "plot_trajectory",
    "plot_same_direction",
    "plot_results",
]


#: the paper's result (60 trials per arm), drawn as markers on Figure 2 for the paper scenario
PAPER_REFERENCE: dict[str, float] = {"baseline": 0.52, "proposed": 0.90}

_OBSTACLE_COLORS = ["black", "red", "tab:green", "tab:purple", "tab:orange", "tab:brown"]
_AVOID_COLORS = {"moving": "red", "cylinder": "tab:green", "wall": "darkorange"}
_AVOID_LABELS = {"moving": "avoiding a moving obstacle", "cylinder": "avoiding a cylinder", "wall": "avoiding a wall"}


class PlotInputError(InputError):
    """A results folder that cannot be plotted (missing or malformed files)."""


@functools.lru_cache(maxsize=1)
def _summary_model() -> Any:
    """The parts of a results folder's ``summary.json`` that draw its trials (the arena,
    the goal, the robot, each traced seed's layout, the kit's terms, the traced seeds, the
    scenario file): each may be missing, but one that is there must be what ``run``
    and ``compare`` write."""
    from typing import Annotated

    from pydantic import BaseModel, ConfigDict, Field

    Finite = Annotated[float, Field(allow_inf_nan=False)]
    Size = Annotated[float, Field(allow_inf_nan=False, gt=0)]
    Point = Annotated[list[Finite], Field(min_length=2, max_length=2)]

    class Part(BaseModel):
        model_config = ConfigDict(extra="allow", strict=True)

    class Arena(Part):
        width: Size
        height: Size
        walls: list[Annotated[list[Point], Field(min_length=2, max_length=2)]] = []

    class Circle(Part):
        x: Finite
        y: Finite
        radius: Size

    class Body(Part):
        diameter: Size = 0.0

    class Layout(Part):
        cylinders: list[Circle] = []
        moving: list[Body] = []

    class Terms(Part):
        avoidance_behaviors: list[str] = []
        obstacle_near_proposition: str | None = None
        behavior_codes: list[str] = []

    class Summary(Part):
        arena: Arena | None = None
        goal: Circle | None = None
        robot: Body | None = None
        layouts: dict[str, Layout] | None = None
        robot_terms: Terms | None = None
        trace_seeds: list[int] | None = None
        scenario_file: str | None = None

    return Summary


def check_summary(summary: Mapping[str, Any], file: Path, error: type[InputError] = PlotInputError) -> None:
    """``summary`` (of ``file``) has the parts that draw its trials as ``run`` and
    ``compare`` write them, else ``error`` at the first wrong key (see :func:`_summary_model`);
    ``plot`` and ``replay`` both check a summary with it before they draw anything."""
    from pydantic import ValidationError

    from .errors import format_key_path

    try:
        _summary_model().model_validate(summary)
    except ValidationError as exc:
        err = exc.errors()[0]
        raise error(f"{err['msg']} (got {json.dumps(err.get('input'))[:60]}): not a summary written by bayesarb",
                    file=file, key_path=format_key_path(err["loc"], summary)) from None


@dataclass
class Scene:
    """What is drawn under a trajectory: the pen, its inner walls, cylinders, the goal."""

    width: float
    height: float
    walls: list[tuple[tuple[float, float], tuple[float, float]]]
    cylinders: list[tuple[float, float, float]]
    goal: tuple[float, float, float]
    #: m: the moving obstacles' radius (0 with none)
    obstacle_radius: float = 0.0
    #: the robot kit's terms: what starts an avoidance, the behavior axis's order
    terms: RobotTerms = NO_TERMS


@dataclass
class ResultsFolder:
    """A loaded ``compare --out`` folder."""

    path: Path
    summary: dict[str, Any]
    traces: dict[tuple[str, int], list[dict[str, Any]]] = field(default_factory=dict)

    @property
    def name(self) -> str:
        return str(self.summary.get("scenario", self.path.name))

    def scene(self, seed: int) -> Scene:
        """The layout of trial ``seed``: from summary.json, else rebuilt from the scenario file."""
        s = self.summary
        layout = (s.get("layouts") or {}).get(str(seed))
        arena, goal = s.get("arena"), s.get("goal")
        if layout is None or arena is None or goal is None:
            return _scene_from_scenario(self, seed)
        cyl = [(float(c["x"]), float(c["y"]), float(c["radius"])) for c in layout.get("cylinders", [])]
        moving = layout.get("moving") or []
        r_obst = float(moving[0]["diameter"]) / 2 if moving and "diameter" in moving[0] else 0.0
        walls = [((float(a[0]), float(a[1])), (float(b[0]), float(b[1]))) for a, b in arena.get("walls", [])]
        return Scene(float(arena["width"]), float(arena["height"]), walls, cyl,
                     (float(goal["x"]), float(goal["y"]), float(goal["radius"])), r_obst, self.terms)

    @property
    def terms(self) -> RobotTerms:
        """The robot kit's terms: from summary.json (``robot_terms``), else from the
        perception of the scenario file it names, else none."""
        doc = self.summary.get("robot_terms")
        if isinstance(doc, dict):
            return RobotTerms.from_json(doc)
        file = self.summary.get("scenario_file")
        if not file or not Path(str(file)).is_file():
            return NO_TERMS
        from .scenario import load_scenario

        return terms_of(load_scenario(file))

    def trace_seeds(self, arm: str) -> list[int]:
        order = [int(x) for x in self.summary.get("trace_seeds") or []]
        have = [seed for (a, seed) in self.traces if a == arm]
        return [x for x in order if x in have] + sorted(x for x in have if x not in order)


def _scene_from_scenario(res: ResultsFolder, seed: int) -> Scene:
    from .scenario import load_scenario, sample_layout

    file = res.summary.get("scenario_file")
    if not file:
        raise PlotInputError("summary.json has no layouts and no scenario_file to rebuild them from",
                             file=res.path / "summary.json")
    try:
        sc = load_scenario(file)
    except InputError as exc:
        raise PlotInputError(f"no layouts to draw the trial from, and this scenario file cannot rebuild them: {exc}",
                             file=res.path / "summary.json", key_path="scenario_file") from None
    lay = sample_layout(sc, int(seed))
    r_obst = lay.moving[0].diameter / 2 if lay.moving else 0.0
    walls = [((float(a[0]), float(a[1])), (float(b[0]), float(b[1]))) for a, b in sc.arena.walls]
    return Scene(sc.arena.width, sc.arena.height, walls, [(c.x, c.y, c.radius) for c in lay.cylinders],
                 (sc.goal.x, sc.goal.y, sc.goal.radius), r_obst, terms_of(sc))


def _read_json(path: Path) -> Any:
    if not path.exists():
        raise PlotInputError("not found: is this a results folder written by 'bayesarb compare --out'?", file=path)
    try:
        return json.loads(read_text(path, PlotInputError))
    except json.JSONDecodeError as exc:
        raise PlotInputError(f"invalid JSON: line {exc.lineno}, column {exc.colno}: {exc.msg}", file=path) from None


def _read_jsonl(path: Path) -> list[dict[str, Any]]:
    from .replay import read_trace  # the one trace reader; replay imports this module

    return read_trace(path, PlotInputError, "plot")


def _check_rate(arm: Mapping[str, Any], file: Path, key: str) -> None:
    """An arm's ``success_rate`` and ``ci95`` are what Figure 2 draws: a rate in [0, 1]
    inside its interval [lo, hi] (a Wilson interval always holds the rate)."""
    def number(v: Any) -> bool:
        return isinstance(v, (int, float)) and not isinstance(v, bool) and math.isfinite(v)

    rate, ci = arm["success_rate"], arm["ci95"]
    if not number(rate) or not 0 <= rate <= 1:
        raise PlotInputError(f"must be a number in [0, 1], got {rate!r}", file=file, key_path=f"{key}.success_rate")
    if (not isinstance(ci, list) or len(ci) != 2 or not all(number(v) for v in ci)
            or not 0 <= ci[0] <= rate + 1e-9 or not rate - 1e-9 <= ci[1] <= 1):
        raise PlotInputError(f"must be [lo, hi] with 0 <= lo <= success_rate ({rate}) <= hi <= 1, got {ci!r}",
                             file=file, key_path=f"{key}.ci95")


def load_results(folder: str | Path) -> ResultsFolder:
    """Read ``summary.json`` and every ``traces/<arm>-<seed>.jsonl`` of a compare folder."""
    path = Path(folder)
    if not path.exists():
        raise PlotInputError("results folder not found", file=path)
    if not path.is_dir():
        raise PlotInputError("not a folder (give the folder 'bayesarb compare --out' wrote)", file=path)
    why = results_incomplete(path)
    if why is not None:
        raise PlotInputError(f"{why}; nothing is plotted from an incomplete results folder", file=path)
    summary = _read_json(path / "summary.json")
    if not isinstance(summary, dict):
        raise PlotInputError("must be a JSON object", file=path / "summary.json")
    arms = summary.get("arms")
    if not isinstance(arms, dict) or not arms:
        run = "outcome" in summary and isinstance(summary.get("arm"), str)
        raise PlotInputError("no 'arms': not a comparison summary" + (
            "; it is one run's (bayesarb run): plot takes a folder of compare or sweep, and "
            f"'bayesarb replay {path}' shows the run" if run else ""), file=path / "summary.json", key_path="arms")
    for arm, a in arms.items():
        for key in ("success_rate", "ci95"):
            if not isinstance(a, dict) or key not in a:
                raise PlotInputError("missing", file=path / "summary.json", key_path=f"arms.{arm}.{key}")
        _check_rate(a, path / "summary.json", f"arms.{arm}")
    check_summary(summary, path / "summary.json")
    res = ResultsFolder(path, summary)
    tdir = path / "traces"
    if tdir.is_dir():
        for f in sorted(tdir.glob("*.jsonl")):
            arm, _, seed = f.stem.rpartition("-")
            if not arm or not seed.isdigit():
                continue  # not ours
            res.traces[(arm, int(seed))] = _read_jsonl(f)
    return res


# -- reading traces -----------------------------------------------------------------------


def behavior_series(rows: Sequence[Mapping[str, Any]], codes: dict[str, int] | None = None) -> tuple[
        np.ndarray, np.ndarray, dict[str, int]]:
    """Time and the code of the running behavior per tick (NaN before the first selection).

    Modules outside ``codes`` (e.g. the kit's order, :meth:`RobotTerms.behavior_codes`)
    get the next free codes, in order of appearance. Returns (times, codes, the code
    table used).
    """
    table = dict(codes or {})
    t = np.array([float(r["time"]) for r in rows])
    y = np.full(len(rows), np.nan)
    for k, r in enumerate(rows):
        name = r.get("running")
        if name is None:
            continue
        if name not in table:
            table[name] = max(table.values(), default=0) + 1
        y[k] = table[name]
    return t, y, table


def headings_deg(rows: Sequence[Mapping[str, Any]]) -> np.ndarray:
    """The robot's heading per tick in degrees, unwrapped (no jumps at ±180°)."""
    return np.degrees(np.unwrap(np.array([float(r["pose"][2]) for r in rows]))) if rows else np.array([])


def nearest_obstacle(x: float, y: float, obstacles: Mapping[str, Sequence[float]], scene: Scene) -> tuple[
        float, str]:
    """The nearest thing to the point (x, y): its distance from the point to the thing's
    surface (metres) and its kind, ``moving`` (an obstacle robot at the given positions),
    ``cylinder`` or ``wall`` (the pen's sides and inner walls)."""
    cands = [(math.hypot(x - o[0], y - o[1]) - scene.obstacle_radius, "moving") for o in obstacles.values()]
    cands += [(math.hypot(x - cx, y - cy) - cr, "cylinder") for cx, cy, cr in scene.cylinders]
    w, h = scene.width, scene.height
    pen = [((0, 0), (w, 0)), ((w, 0), (w, h)), ((w, h), (0, h)), ((0, h), (0, 0))]
    cands += [(segment_distance(x, y, a, b), "wall") for a, b in pen + list(scene.walls)]
    return min(cands)


def avoidance_events(rows: Sequence[Mapping[str, Any]], scene: Scene | None = None,
                     terms: RobotTerms | None = None) -> list[dict[str, Any]]:
    """The ticks where an avoidance starts, as the control loop counts them
    (:meth:`RobotTerms.starts_avoidance` of ``terms``, by default the scene's).

    With a ``scene``, each event says what was nearest the robot then: ``moving`` (an
    obstacle robot), ``cylinder`` or ``wall`` (the paper's Figure 4 marks all three).
    """
    rule = terms if terms is not None else (scene.terms if scene is not None else NO_TERMS)
    out = []
    running = None
    for r in rows:
        sel = r.get("selected")
        if rule.starts_avoidance(sel, running, r.get("propositions") or ()):
            x, y = float(r["pose"][0]), float(r["pose"][1])
            what = None if scene is None else nearest_obstacle(x, y, r.get("obstacles") or {}, scene)[1]
            out.append({"tick": r.get("tick"), "time": float(r["time"]), "x": x, "y": y, "behavior": sel,
                        "nearest": what})
        if r.get("running") is not None:
            running = r.get("running")
    return out


# -- drawing ------------------------------------------------------------------------------


def _figure(width: float, height: float) -> Any:
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    fig = Figure(figsize=(width, height), dpi=110, layout="constrained")
    FigureCanvasAgg(fig)  # the Agg canvas: PNG output without a display or pyplot
    return fig


def _save(fig: Any, path: Path) -> Path:
    path.parent.mkdir(parents=True, exist_ok=True)
    tmp = path.with_name(f".{path.name}.tmp.png")
    fig.savefig(tmp, format="png")
    tmp.replace(path)  # never a half-written PNG under the final name
    return path


def plot_success(summary: Mapping[str, Any], path: str | Path, reference: Mapping[str, float] | None = None) -> Path:
    """Figure 2: success rate per arm with its 95% Wilson interval; dark bar = proposed."""
    arms = [a for a in ("baseline", "proposed") if a in summary["arms"]] + \
        [a for a in summary["arms"] if a not in ("baseline", "proposed")]
    fig = _figure(max(4.2, 1.25 * len(arms) + 1.7), 4.0)
    ax = fig.add_subplot()
    rates = [float(summary["arms"][a]["success_rate"]) for a in arms]
    lo = [r - float(summary["arms"][a]["ci95"][0]) for a, r in zip(arms, rates)]
    hi = [float(summary["arms"][a]["ci95"][1]) - r for a, r in zip(arms, rates)]
    colors = ["0.25" if a == "proposed" else "0.78" for a in arms]
    x = np.arange(len(arms))
    ax.bar(x, rates, width=0.6, color=colors, edgecolor="black", yerr=[lo, hi], capsize=6,
           error_kw={"elinewidth": 1.2})
    labels = {"baseline": "behavior network\n(β ≡ 0)", "proposed": "proposed\n(Bayesian bias)",
              "baseline-tiebreak": "baseline,\nfixed ties", "oracle-bias": "oracle\nbias"}
    ax.set_xticks(x, [labels.get(a, a) for a in arms])
    for xi, a, r in zip(x, arms, rates):
        n = summary["arms"][a].get("trials", summary.get("trials"))
        k = summary["arms"][a].get("successes")
        text = f"{100 * r:.0f}%" + (f"\n({k}/{n})" if k is not None and n else "")
        ax.text(xi, 0.03, text, ha="center", va="bottom", color="white" if a == "proposed" else "black", fontsize=9)
    if reference:
        pts = [(xi, reference[a]) for xi, a in zip(x, arms) if a in reference]
        ax.plot([p[0] for p in pts], [p[1] for p in pts], "D", mfc="none", mec="tab:blue", ms=8,
                label="paper (60 trials)")
        ax.legend(loc="upper left", fontsize=8, frameon=False)
    ax.set_ylim(0, 1.05)
    ax.set_ylabel("success rate")
    p = summary.get("fisher_p")
    ptext = f", Fisher p = {p:.2g}" if isinstance(p, (int, float)) else ""
    ax.set_title(f"{summary.get('scenario', '')}: {summary.get('trials', '?')} trials per arm, "
                 f"seed {summary.get('seed', '?')}{ptext}", fontsize=9)
    return _save(fig, Path(path))


def _behavior_axis(ax: Any, table: Mapping[str, int]) -> None:
    ticks = sorted(table.items(), key=lambda kv: kv[1])
    ax.set_yticks([v for _, v in ticks], [f"{v} {k.replace('_', ' ')}" for k, v in ticks], fontsize=8)
    ax.set_ylim(0.5, max(table.values()) + 0.5)
    ax.set_ylabel("behavior")


def plot_behaviors_angles(baseline: Sequence[Mapping[str, Any]], proposed: Sequence[Mapping[str, Any]],
                          path: str | Path, title: str = "",
                          labels: tuple[str, str] = ("behavior network (β ≡ 0)", "proposed"),
                          codes: Mapping[str, int] | None = None) -> Path:
    """Figure 3: (a) behavior sequence, (b) heading angle over time of two arms from the
    same start; solid = the first (by default the baseline), dashed = the second."""
    fig = _figure(7.0, 5.2)
    ax1, ax2 = fig.subplots(2, 1, sharex=True)
    _, _, table = behavior_series(list(baseline) + list(proposed), dict(codes or {}))
    for rows, style, label in ((baseline, "-", labels[0]), (proposed, "--", labels[1])):
        t, y, _ = behavior_series(rows, table)
        ax1.step(t, y, style, where="post", color="black" if style == "-" else "tab:blue", label=label, lw=1.3)
        ax2.plot(t, headings_deg(rows), style, color="black" if style == "-" else "tab:blue", label=label, lw=1.3)
    _behavior_axis(ax1, table)
    ax1.set_title("(a) behaviors", fontsize=9, loc="left")
    ax1.legend(fontsize=8, loc="upper right", frameon=False)
    ax2.set_title("(b) heading angle", fontsize=9, loc="left")
    ax2.set_ylabel("heading (degrees, unwrapped)")
    ax2.set_xlabel("time (s)")
    if title:
        fig.suptitle(title, fontsize=10)
    return _save(fig, Path(path))


def _draw_trajectory(ax: Any, rows: Sequence[Mapping[str, Any]], scene: Scene, events: Sequence[Mapping[str, Any]],
                     legend: bool = True) -> None:
    from matplotlib.patches import Circle, Rectangle

    ax.add_patch(Rectangle((0, 0), scene.width, scene.height, fill=False, lw=2.5, ec="saddlebrown"))
    for a, b in scene.walls:
        ax.plot([a[0], b[0]], [a[1], b[1]], color="saddlebrown", lw=2.5)
    gx, gy, gr = scene.goal
    ax.add_patch(Circle((gx, gy), gr, color="gold", alpha=0.35, lw=0))
    ax.plot([gx], [gy], "*", color="orange", ms=12, label="goal light")
    for k, (cx, cy, cr) in enumerate(scene.cylinders):
        ax.add_patch(Circle((cx, cy), cr, fc="white", ec="0.3", lw=1.2, label="cylinder" if k == 0 else None))
    names = sorted({n for r in rows for n in (r.get("obstacles") or {})})
    for k, name in enumerate(names):
        pts = np.array([r["obstacles"][name][:2] for r in rows if name in (r.get("obstacles") or {})])
        color = _OBSTACLE_COLORS[k % len(_OBSTACLE_COLORS)]
        ax.plot(pts[:, 0], pts[:, 1], color=color, lw=1.0, label=name)
        ax.plot(pts[:1, 0], pts[:1, 1], "o", color=color, ms=3)
    xy = np.array([r["pose"][:2] for r in rows])
    if len(xy):
        ax.plot(xy[:, 0], xy[:, 1], color="tab:blue", lw=1.6, label="robot")
        ax.plot(xy[:1, 0], xy[:1, 1], "s", color="tab:blue", ms=5)
        last = rows[-1]
        if any(e.get("kind") == "collision" and e.get("body", "robot") == "robot" for e in last.get("events") or []):
            ax.plot(xy[-1:, 0], xy[-1:, 1], "x", color="red", ms=10, mew=2, label="collision")
    for e in events:
        color = _AVOID_COLORS.get(e.get("nearest") or "", "tab:cyan")
        ax.add_patch(Circle((e["x"], e["y"]), 0.05, fill=False, ec=color, lw=1.6, ls="--"))
    ax.set_xlim(-0.03, scene.width + 0.03)
    ax.set_ylim(-0.03, scene.height + 0.03)
    ax.set_aspect("equal")
    ax.set_xlabel("x (m)")
    ax.set_ylabel("y (m)")
    if legend:
        ax.legend(fontsize=7, loc="best", frameon=True, framealpha=0.8)


def _draw_behaviors(ax: Any, rows: Sequence[Mapping[str, Any]], events: Sequence[Mapping[str, Any]],
                    scene: Scene) -> None:
    t, y, table = behavior_series(rows, scene.terms.behavior_codes())
    ax.step(t, y, where="post", color="tab:blue", lw=1.3)
    shown: set[str] = set()
    for e in events:
        kind = e.get("nearest") or ""
        label = None
        if kind not in shown:
            shown.add(kind)
            n = sum(1 for x in events if (x.get("nearest") or "") == kind)
            label = f"{_AVOID_LABELS.get(kind, 'avoidance')} ({n})"
        ax.plot([e["time"]], [table.get(e["behavior"], np.nan)], "o", ms=11, mfc="none",
                mec=_AVOID_COLORS.get(kind, "tab:cyan"), mew=1.6, label=label)
    if shown:
        ax.legend(fontsize=7, loc="upper right", frameon=False)
    _behavior_axis(ax, table)
    ax.set_xlabel("time (s)")


def _outcome_text(rows: Sequence[Mapping[str, Any]]) -> str:
    if not rows:
        return "empty trace"
    for e in rows[-1].get("events") or []:
        if e.get("body", "robot") == "robot" and e.get("kind") == "collision":
            return f"collision with {e.get('other')}"
        if e.get("body", "robot") == "robot" and e.get("kind") == "goal":
            return f"goal reached at {float(rows[-1]['time']):.1f} s"
    return f"stopped at {float(rows[-1]['time']):.1f} s"


def plot_trajectory(rows: Sequence[Mapping[str, Any]], scene: Scene, path: str | Path, title: str = "") -> Path:
    """Figure 4: (a) trajectories with the avoidance events circled, (b) behavior over time."""
    events = avoidance_events(rows, scene)
    fig = _figure(10.0, 4.6)
    ax1, ax2 = fig.subplots(1, 2, width_ratios=[1, 1.25])
    _draw_trajectory(ax1, rows, scene, events)
    ax1.set_title("(a) trajectories", fontsize=9, loc="left")
    _draw_behaviors(ax2, rows, events, scene)
    ax2.set_title("(b) behavior over time, avoidances circled", fontsize=9, loc="left")
    fig.suptitle((title + ": " if title else "") + _outcome_text(rows), fontsize=10)
    return _save(fig, Path(path))


def plot_same_direction(cases: Sequence[tuple[str, Sequence[Mapping[str, Any]], Scene]], path: str | Path) -> Path:
    """Figure 5: per case (column) the trajectory (top) and the behavior sequence (bottom)."""
    if not cases:
        raise PlotInputError("no same-direction case to plot")
    fig = _figure(4.8 * len(cases), 8.0)
    axes = fig.subplots(2, len(cases), squeeze=False, height_ratios=[1.4, 1])
    letters = "abcdefghijklmnopqrstuvwxyz"
    for k, (label, rows, scene) in enumerate(cases):
        events = avoidance_events(rows, scene)
        _draw_trajectory(axes[0][k], rows, scene, events, legend=(k == 0))
        axes[0][k].set_title(f"({letters[k]}) {label}\n{_outcome_text(rows)}", fontsize=9, loc="left")
        _draw_behaviors(axes[1][k], rows, events, scene)
        axes[1][k].set_title(f"({letters[len(cases) + k]}) behaviors in ({letters[k]})", fontsize=9, loc="left")
    return _save(fig, Path(path))


# -- the whole folder -----------------------------------------------------------------------


def _has_avoidance(rows: Sequence[Mapping[str, Any]], terms: RobotTerms) -> bool:
    return bool(avoidance_events(rows, terms=terms))


def _succeeded(rows: Sequence[Mapping[str, Any]]) -> bool:
    return bool(rows) and any(e.get("kind") == "goal" for e in rows[-1].get("events") or [])


def pick_pair_seed(res: ResultsFolder, first: str = "baseline", second: str = "proposed") -> int | None:
    """Figure 3's start: the first traced seed where both arms turn to avoid something,
    else the first seed traced in both arms."""
    both = [s for s in res.trace_seeds(first) if (second, s) in res.traces]
    terms = res.terms
    for s in both:
        if _has_avoidance(res.traces[(first, s)], terms) and _has_avoidance(res.traces[(second, s)], terms):
            return s
    return both[0] if both else None


def pick_trajectory_seed(res: ResultsFolder, arm: str = "proposed") -> int | None:
    """Figure 4's trial: the first traced seed of ``arm`` that reaches the goal after at
    least one avoidance, else the first that reaches the goal, else the first traced."""
    seeds = res.trace_seeds(arm)
    terms = res.terms
    for test in (lambda r: _succeeded(r) and _has_avoidance(r, terms), _succeeded):
        for s in seeds:
            if test(res.traces[(arm, s)]):
                return s
    return seeds[0] if seeds else None


def plot_results(folder: str | Path, out: str | Path | None = None,
                 same_direction: Sequence[str | Path] = (),
                 pair: Sequence[str] = ("baseline", "proposed")) -> tuple[list[Path], list[str]]:
    """Write every figure the folder supports; return (files written, notes on what was skipped).

    Figure 2 has a bar per arm of the comparison; the per-trial figures show the two arms
    of ``pair`` (Figure 3 both from one start, solid the first; Figure 4 the second).
    Every folder (the results and each ``same_direction`` one) and the output location are
    checked before the first figure is written: a bad argument leaves no figure behind.
    """
    res = load_results(folder)
    if len(pair) != 2 or pair[0] == pair[1]:
        raise PlotInputError(f"--arms takes two different arms, got {','.join(pair)}", key_path="--arms")
    first, second = pair
    for arm in pair:
        if arm not in res.summary["arms"]:
            from .errors import UnknownNameError

            raise UnknownNameError("arm", arm, res.summary["arms"], file=res.path / "summary.json",
                                   key_path="--arms")
    out_dir = check_output_dir(out) if out is not None else check_output_dir(res.path, "RESULTS_DIR")
    cases = []
    for d in same_direction:
        other = load_results(d)
        s = pick_trajectory_seed(other)
        if s is None:
            raise PlotInputError("holds no trace of the proposed arm (run compare with --out)", file=other.path)
        cases.append((f"{other.name}, seed {s}", other.traces[("proposed", s)], other.scene(s)))
    written: list[Path] = []
    notes: list[str] = []
    reference = PAPER_REFERENCE if res.summary.get("scenario") == "paper" else None
    written.append(plot_success(res.summary, out_dir / "fig2_success.png", reference))
    seed = pick_pair_seed(res, first, second)
    if seed is None:
        notes.append(f"fig3 skipped: {res.path / 'traces'} holds no trial traced in both arms")
    else:
        names = {"baseline": "baseline (β ≡ 0)"}
        labels = ("behavior network (β ≡ 0)" if first == "baseline" else first, second)
        written.append(plot_behaviors_angles(res.traces[(first, seed)], res.traces[(second, seed)],
                                             out_dir / "fig3_behaviors_angles.png",
                                             f"{res.name}, seed {seed}: solid {names.get(first, first)}, "
                                             f"dashed {names.get(second, second)}", labels,
                                             res.terms.behavior_codes()))
    seed4 = pick_trajectory_seed(res, second)
    if seed4 is None:
        notes.append(f"fig4 skipped: {res.path / 'traces'} holds no trace of the {second} arm")
    else:
        written.append(plot_trajectory(res.traces[(second, seed4)], res.scene(seed4),
                                       out_dir / "fig4_trajectory.png", f"{res.name}, {second}, seed {seed4}"))
    if cases:
        written.append(plot_same_direction(cases, out_dir / "fig5_same_direction.png"))
    else:
        notes.append("fig5 skipped: give the same-direction results folders with --same-direction DIR...")
    return written, notes
