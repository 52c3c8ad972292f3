"""Reading episodes back for ``bayesarb replay``: which traces a results folder holds, one
trial's arms side by side, and the compact per-tick document the replay page draws.

A source is any of:

* a ``bayesarb compare --out`` folder: ``summary.json`` and ``traces/<arm>-<seed>.jsonl``
  (the arms are whatever trace files are there, in the order of the summary's ``arms``);
* a ``bayesarb run --out`` folder: ``summary.json`` (its ``arm`` and ``seed``) and ``trace.jsonl``;
* one trace file (``<arm>-<seed>.jsonl``, or ``trace.jsonl`` beside a run's summary).

The arena comes from the summary's ``arena``, ``goal`` and ``layouts`` (else from its
``scenario_file``); without either the page draws the robot and obstacles with no walls
and says so. The IR rays come from the sensor plugin's declared ``directions_deg`` and
``range_m``. A trace that lacks what a panel needs leaves that panel empty with a note.
"""

from __future__ import annotations

import json
import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from .errors import InputError, format_key_path
from .fileio import regular_file
from .kit import NO_TERMS, RobotTerms, registered_terms
from .plotting import ResultsFolder, Scene, avoidance_events, check_summary, headings_deg, nearest_obstacle

__all__ = ["ReplayInputError", "Holdings", "discover", "read_trace", "replay_document", "load_replay"]


class ReplayInputError(InputError):
    """A source that holds no trace, or not the trial or arm asked for, or a broken trace."""


@dataclass
class Holdings:
    """What a source holds: its summary (or ``None``) and a trace file per (arm, seed)."""

    path: Path
    summary: dict[str, Any] | None
    summary_path: Path | None
    traces: dict[tuple[str, int | None], Path] = field(default_factory=dict)

    def arms(self) -> list[str]:
        """Arm names, in the summary's order first, then as the trace files name them."""
        held = {a for a, _ in self.traces}
        order = list((self.summary or {}).get("arms") or []) if isinstance((self.summary or {}).get("arms"),
                                                                           (dict, list)) else []
        return [a for a in order if a in held] + sorted(held - set(order))

    def seeds(self, arm: str | None = None) -> list[int | None]:
        order = [int(s) for s in (self.summary or {}).get("trace_seeds") or [] if isinstance(s, int)]
        have = {s for a, s in self.traces if arm is None or a == arm}
        return [s for s in order if s in have] + sorted((s for s in have if s not in order),
                                                        key=lambda s: -1 if s is None else s)

    def describe(self) -> str:
        """What is there, for error messages: each arm with the seeds it holds."""
        parts = []
        for a in self.arms():
            seeds = ", ".join("?" if s is None else str(s) for s in self.seeds(a))
            parts.append(f"{a} (seeds {seeds})")
        return "; ".join(parts) or "no traces"


def _read_summary(path: Path) -> dict[str, Any] | None:
    if not path.is_file():
        return None
    try:
        doc = json.loads(path.read_text(encoding="utf-8"))
    except (OSError, UnicodeDecodeError) as exc:
        raise ReplayInputError(f"cannot read: {exc}", file=path) from None
    except json.JSONDecodeError as exc:
        raise ReplayInputError(f"invalid JSON: line {exc.lineno}, column {exc.colno}: {exc.msg}", file=path) from None
    if not isinstance(doc, dict):
        raise ReplayInputError("must be a JSON object", file=path)
    check_summary(doc, path, ReplayInputError)
    return doc


def _arm_seed_of(file: Path) -> tuple[str, int] | None:
    arm, _, seed = file.stem.rpartition("-")
    return (arm, int(seed)) if arm and seed.isdigit() else None


def discover(source: str | Path) -> Holdings:
    """Find the traces a results folder, a run folder or a single trace file holds."""
    path = Path(source)
    if not path.exists():
        raise ReplayInputError("not found (give a 'compare --out' or 'run --out' folder, or a trace .jsonl)",
                               file=path)
    if not path.is_dir():
        regular_file(path, ReplayInputError)  # a device or a FIFO: neither a folder nor a trace
        parent = path.parent
        if parent.name == "traces" and (parent.parent / "summary.json").is_file():
            summary_path = parent.parent / "summary.json"
        elif (parent / "summary.json").is_file():
            summary_path = parent / "summary.json"
        else:
            summary_path = None
        summary = _read_summary(summary_path) if summary_path else None
        named: tuple[str, int | None] | None = _arm_seed_of(path)
        if named is None and summary is not None and isinstance(summary.get("arm"), str):
            named = (summary["arm"], summary.get("seed") if isinstance(summary.get("seed"), int) else None)
        arm, seed = named if named is not None else (path.stem, None)
        return Holdings(path, summary, summary_path, {(arm, seed): path})
    summary_path = path / "summary.json"
    summary = _read_summary(summary_path)
    held = Holdings(path, summary, summary_path if summary is not None else None)
    tdir = path / "traces"
    if tdir.is_dir():
        for f in sorted(tdir.glob("*.jsonl")):
            named = _arm_seed_of(f)
            if named is not None:
                held.traces[named] = f
    if not held.traces and (path / "trace.jsonl").is_file():
        s = summary or {}
        named_arm = s.get("arm")
        arm = named_arm if isinstance(named_arm, str) else "trace"
        held.traces[(arm, s.get("seed") if isinstance(s.get("seed"), int) else None)] = path / "trace.jsonl"
    if not held.traces:
        there = sorted(p.name + ("/" if p.is_dir() else "") for p in path.iterdir())
        hint = " ('bayesarb compare --out' writes traces/ for its first trials, 'bayesarb run --out' trace.jsonl)"
        raise ReplayInputError("holds no traces: neither traces/<arm>-<seed>.jsonl nor trace.jsonl; it holds: "
                               + (", ".join(there[:20]) or "nothing") + hint, file=path)
    return held


def _row_model() -> Any:
    """The shape of a trace row as far as the page reads it: ``time`` and ``pose`` are
    required, every other field may be missing (older traces, other perceptions or worlds),
    but one that is there must have the type the control loop writes."""
    from pydantic import BaseModel, ConfigDict

    Num = float | None

    class Record(BaseModel):
        model_config = ConfigDict(extra="allow", strict=True)
        activation: dict[str, Num] = {}
        executable: dict[str, bool | None] = {}
        theta: Num = None

    class Effect(BaseModel):
        model_config = ConfigDict(extra="allow", strict=True)
        node: str
        gate: bool | None = None
        module: str | None = None
        posterior: dict[str, Num] = {}

    class Event(BaseModel):
        model_config = ConfigDict(extra="allow", strict=True)
        kind: str
        body: str | None = None
        other: str | None = None

    class Row(BaseModel):
        model_config = ConfigDict(extra="allow", strict=True)
        time: float
        pose: list[float]
        tick: int | None = None
        obstacles: dict[str, list[float]] = {}
        readings: dict[str, list[Num]] = {}
        propositions: list[str] = []
        posteriors: dict[str, list[Num]] | None = None
        bias: dict[str, Num] = {}
        effects: list[Effect] = []
        record: Record | None = None
        selected: str | None = None
        running: str | None = None
        events: list[Event] = []

    return Row


def read_trace(path: Path, error: type[InputError] = ReplayInputError, use: str = "replay") -> list[dict[str, Any]]:
    """Every row of a trace file; a line that is not a whole trace row is ``error`` naming
    it. The one reader of traces for what draws them (``replay``, ``plot``): a row's
    ``time`` and ``pose`` are finite numbers, and every field there has the type the
    control loop writes."""
    regular_file(path, error)  # a FIFO among a folder's traces would block forever
    try:
        text = path.read_text(encoding="utf-8")
    except (OSError, UnicodeDecodeError) as exc:
        raise error(f"cannot read: {exc}", file=path) from None
    from pydantic import ValidationError

    model = _row_model()
    lines = text.splitlines()
    rows = []
    for k, line in enumerate(lines, 1):
        if not line.strip():
            continue
        try:
            row = json.loads(line)
        except json.JSONDecodeError as exc:
            cut = " (the file ends there: truncated)" if k == len(lines) else ""
            raise error(f"not a whole JSON line: {exc.msg}{cut}; lines 1-{k - 1} of {len(lines)} are "
                        "readable (re-run the trial to rewrite its trace)",
                        file=path, key_path=f"line {k}") from None
        if not isinstance(row, dict) or "time" not in row or "pose" not in row:
            raise error("not a trace row (a JSON object per tick, with 'time' and 'pose')", file=path,
                        key_path=f"line {k}")
        try:
            model.model_validate(row)
        except ValidationError as exc:
            err = exc.errors()[0]
            where = format_key_path(err["loc"], row)
            raise error(f"{err['msg']} (got {json.dumps(err.get('input'))[:60]})", file=path,
                        key_path=f"line {k}: {where}") from None
        if len(row["pose"]) < 3:
            raise error(f"pose must be [x, y, heading], got {row['pose']!r}", file=path, key_path=f"line {k}: pose")
        for key, values in (("time", [row["time"]]), ("pose", row["pose"])):
            if not all(math.isfinite(v) for v in values):
                raise error(f"must be finite, got {row[key]!r}", file=path, key_path=f"line {k}: {key}")
        short = next((name for name, p in row.get("obstacles", {}).items() if len(p) < 2), None)
        if short is not None:
            raise error(f"an obstacle's position must be [x, y, ...], got {row['obstacles'][short]!r}", file=path,
                        key_path=f"line {k}: obstacles.{short}")
        rows.append(row)
    if not rows:
        raise error(f"empty trace: no tick to {use} (re-run the trial to rewrite its trace)", file=path)
    return rows


# -- the page's document ------------------------------------------------------------------------


def _r(v: Any, nd: int) -> float | None:
    try:
        f = float(v)
    except (TypeError, ValueError):
        return None
    return round(f, nd) if math.isfinite(f) else None


def _scene(held: Holdings, seed: int | None) -> tuple[Scene | None, str | None]:
    s = held.summary
    if s is None or seed is None:
        return None, "no summary.json with the arena beside this trace: walls, cylinders and goal are not drawn"
    try:
        return ResultsFolder(held.path, s).scene(seed), None
    except InputError as exc:
        return None, f"the arena cannot be drawn: {exc.problem}"


def _robot_radius(summary: Mapping[str, Any] | None) -> float:
    from .scenario import RobotSpec

    d = ((summary or {}).get("robot") or {}).get("diameter")
    return float(d if isinstance(d, (int, float)) and d > 0 else RobotSpec.model_fields["diameter"].default) / 2


def _sensor_geometry(names: Sequence[str]) -> dict[str, dict[str, Any]]:
    """The declared pointing directions (and range) of each sensor the trace read."""
    from .plugins import get_host

    out: dict[str, dict[str, Any]] = {}
    try:
        host = get_host()
    except Exception:  # a broken plugin must not stop a replay: rays are then not drawn
        return out
    for name in names:
        try:
            sensor = host.get("sensor", name).factory()
        except Exception:  # an unknown or unbuildable sensor: its rays are not drawn
            continue
        dirs = getattr(sensor, "directions_deg", None)
        if dirs:
            rng = getattr(sensor, "range_m", None)
            out[name] = {"directions_deg": [float(a) for a in dirs],
                         "range_m": None if rng is None else float(rng),
                         "full_scale": float(getattr(sensor, "full_scale", 1.0))}
    return out


def _outcome(rows: Sequence[Mapping[str, Any]]) -> str:
    for e in rows[-1].get("events") or []:
        if not isinstance(e, dict) or e.get("body", "robot") != "robot":
            continue
        if e.get("kind") == "collision":
            return f"collision with {e.get('other')} at {float(rows[-1]['time']):.1f} s"
        if e.get("kind") == "goal":
            return f"goal reached at {float(rows[-1]['time']):.1f} s"
    return f"stopped at {float(rows[-1]['time']):.1f} s (timeout)"


def _episode(arm: str, rows: list[dict[str, Any]], scene: Scene | None, r_robot: float,
             terms: RobotTerms) -> dict[str, Any]:
    """One arm's episode as columns (one value per tick), with notes for what is missing."""
    n = len(rows)
    notes: dict[str, str] = {}
    ep: dict[str, Any] = {"arm": arm, "ticks": n, "outcome": _outcome(rows)}
    ep["t"] = [_r(r["time"], 3) for r in rows]
    ep["x"] = [_r(r["pose"][0], 4) for r in rows]
    ep["y"] = [_r(r["pose"][1], 4) for r in rows]
    ep["h"] = [_r(r["pose"][2], 4) for r in rows]
    ep["heading_deg"] = [_r(v, 2) for v in headings_deg(rows)]
    names = sorted({k for r in rows for k in (r.get("obstacles") or {}) if isinstance(r.get("obstacles"), dict)})
    obstacles = {}
    for name in names:
        xs, ys = [], []
        for r in rows:
            p = (r.get("obstacles") or {}).get(name)
            if isinstance(p, list) and len(p) >= 2:
                xs.append(_r(p[0], 4))
                ys.append(_r(p[1], 4))
            else:
                xs.append(None)
                ys.append(None)
        obstacles[name] = {"x": xs, "y": ys}
    ep["obstacles"] = obstacles
    if not names:
        notes["obstacles"] = "this trace records no moving obstacles"
    # readings: each sensor's values per tick (rounded to a thousandth of full scale)
    readings: dict[str, list[list[float | None] | None]] = {}
    for name in sorted({k for r in rows for k in (r.get("readings") or {})}):
        readings[name] = [[_r(v, 1) for v in (r.get("readings") or {}).get(name) or []] or None for r in rows]
    ep["readings"] = readings
    if not readings:
        notes["readings"] = "this trace records no sensor readings"
    # the behavior network: modules in the order the records list them
    recs = [r.get("record") if isinstance(r.get("record"), dict) else None for r in rows]
    modules: list[str] = []
    for rec in recs:
        for m in (rec or {}).get("activation") or {}:
            if m not in modules:
                modules.append(m)
    ep["modules"] = modules
    if modules:
        ep["activation"] = {m: [_r(((rec or {}).get("activation") or {}).get(m), 4) for rec in recs] for m in modules}
        ep["executable"] = {m: [1 if ((rec or {}).get("executable") or {}).get(m) else 0 for rec in recs]
                            for m in modules}
        ep["theta"] = [_r((rec or {}).get("theta"), 4) for rec in recs]
    else:
        notes["activation"] = "this trace has no behavior-network records (no 'record' per tick)"
    index = {m: k for k, m in enumerate(modules)}

    def idx(name: Any) -> int | None:
        if name is None:
            return None
        if name not in index:
            index[name] = len(modules)
            modules.append(name)
        return index[name]

    ep["selected"] = [idx(r.get("selected")) for r in rows]
    ep["running"] = [idx(r.get("running")) for r in rows]
    # β per module: the baseline arm has none (β ≡ 0)
    has_post = any(r.get("posteriors") is not None for r in rows)
    if any(r.get("bias") for r in rows) or has_post:
        ep["beta"] = {m: [_r((r.get("bias") or {}).get(m, 0.0), 4) for r in rows] for m in modules}
    else:
        ep["beta"] = None
        notes["beta"] = ("β ≡ 0: this arm runs without the Bayesian bias" if "bias" in rows[0]
                         else "this trace records no β")
    # effect nodes: their states, and per tick the posterior, the gate and where β goes
    nodes: list[str] = []
    states: dict[str, list[str]] = {}
    for r in rows:
        for e in r.get("effects") or []:
            if isinstance(e, dict) and isinstance(e.get("node"), str):
                if e["node"] not in states:
                    nodes.append(e["node"])
                    states[e["node"]] = []
                for s in (e.get("posterior") or {}):
                    if s not in states[e["node"]]:
                        states[e["node"]].append(s)
    if nodes:
        eff: dict[str, Any] = {"nodes": nodes, "states": states, "posterior": {}, "gate": {}, "module": {}}
        for node in nodes:
            post, gate, mod = [], [], []
            for r in rows:
                e = next((e for e in r.get("effects") or [] if isinstance(e, dict) and e.get("node") == node), None)
                p = (e or {}).get("posterior") or {}
                post.append([_r(p.get(s), 4) for s in states[node]] if e else None)
                gate.append(None if e is None else (1 if e.get("gate") else 0))
                mod.append(None if e is None or e.get("module") is None else idx(e.get("module")))
            eff["posterior"][node], eff["gate"][node], eff["module"][node] = post, gate, mod
        ep["effects"] = eff
    else:
        ep["effects"] = None
        notes["effects"] = ("no effect nodes consulted: this arm runs without the Bayesian network"
                            if not has_post else "this trace records no effect nodes")
    # the true propositions, as indices into one vocabulary
    vocab = sorted({p for r in rows for p in (r.get("propositions") or []) if isinstance(p, str)})
    pidx = {p: k for k, p in enumerate(vocab)}
    ep["proposition_names"] = vocab
    ep["propositions"] = [[pidx[p] for p in r.get("propositions") or [] if p in pidx] for r in rows]
    if not any("propositions" in r for r in rows):
        notes["propositions"] = "this trace records no propositions"
    # events: avoidance starts (with what was nearest), collisions, the goal
    events: list[dict[str, Any]] = []
    for e in avoidance_events(rows, scene, terms):
        what = f" ({e['nearest']} nearest)" if e.get("nearest") else ""
        events.append({"tick": int(e["tick"]) if e.get("tick") is not None else None, "kind": "avoidance",
                       "text": f"avoidance starts: {e['behavior']}{what}"})
    for k, r in enumerate(rows):
        for e in r.get("events") or []:
            if not isinstance(e, dict) or e.get("body", "robot") != "robot":
                continue
            kind = str(e.get("kind"))
            text = f"collision with {e.get('other')}" if kind == "collision" else (
                "goal reached" if kind == "goal" else kind)
            events.append({"tick": r.get("tick", k), "kind": kind, "text": text})
    tick_of = {r.get("tick", k): k for k, r in enumerate(rows)}
    for e in events:
        e["index"] = tick_of.get(e["tick"], 0)
    events.sort(key=lambda e: e["index"])
    ep["events"] = events
    # clearance: the robot's edge to the nearest obstacle surface, and what that was
    if scene is not None:
        clear, kinds = [], []
        for r, x, y in zip(rows, ep["x"], ep["y"]):
            d, kind = nearest_obstacle(float(x), float(y), r.get("obstacles") or {}, scene)
            clear.append(_r(d - r_robot, 4))
            kinds.append(kind)
        ep["clearance"], ep["nearest"] = clear, kinds
    else:
        ep["clearance"] = ep["nearest"] = None
        notes["clearance"] = "no arena in the summary: clearance to walls and cylinders is unknown"
    ep["notes"] = notes
    return ep


def replay_document(held: Holdings, seed: int | None = None, arms: Sequence[str] | None = None) -> dict[str, Any]:
    """Choose the trial and arms (checking them against what ``held`` holds), read their
    traces and return the document the page embeds."""
    all_arms = held.arms()
    if arms:
        missing = [a for a in arms if a not in all_arms]
        if missing:
            raise ReplayInputError(f"no trace of arm {', '.join(repr(a) for a in missing)}; it holds: "
                                   f"{held.describe()}", file=held.path, key_path="--arms")
        chosen = list(dict.fromkeys(arms))
    else:
        chosen = all_arms
    if seed is None:
        # the first seed held by the most chosen arms, in the summary's trace order
        seeds = held.seeds()
        best = max(seeds, key=lambda s: (sum((a, s) in held.traces for a in chosen), -seeds.index(s)))
        seed_used = best
    else:
        seed_used = int(seed)
        if not any((a, seed_used) in held.traces for a in chosen):
            raise ReplayInputError(f"no trace of seed {seed_used}; it holds: {held.describe()}",
                                   file=held.path, key_path="--seed")
    lacking = [a for a in chosen if (a, seed_used) not in held.traces]
    if arms and lacking:
        raise ReplayInputError(f"arm {', '.join(repr(a) for a in lacking)} has no trace of seed {seed_used}; "
                               f"it holds: {held.describe()}", file=held.path, key_path="--arms")
    chosen = [a for a in chosen if (a, seed_used) in held.traces]
    scene, scene_note = _scene(held, seed_used)
    summary = held.summary or {}
    r_robot = _robot_radius(summary)
    # the robot kit's terms: the scenario's, else those the installed kits declare
    terms = scene.terms if scene is not None and scene.terms != NO_TERMS else registered_terms()
    episodes = [_episode(a, read_trace(held.traces[(a, seed_used)]), scene, r_robot, terms) for a in chosen]
    sensor_names = sorted({n for ep in episodes for n in ep["readings"]})
    doc: dict[str, Any] = {
        "format": 1,
        "scenario": str(summary.get("scenario") or held.path.stem),
        "seed": seed_used,
        "source": str(held.path),
        "robot_radius": r_robot,
        "control_step": summary.get("control_step"),
        "scene": None if scene is None else {
            "width": scene.width, "height": scene.height,
            "walls": [[a[0], a[1], b[0], b[1]] for a, b in scene.walls],
            "cylinders": [list(c) for c in scene.cylinders],
            "goal": list(scene.goal), "obstacle_radius": scene.obstacle_radius,
        },
        "scene_note": scene_note,
        "sensors": _sensor_geometry(sensor_names),
        "behavior_codes": terms.behavior_codes(),
        "episodes": episodes,
    }
    return doc


def load_replay(source: str | Path, seed: int | None = None, arms: Sequence[str] | None = None) -> dict[str, Any]:
    """:func:`discover` then :func:`replay_document`."""
    return replay_document(discover(source), seed=seed, arms=arms)


# -- the animation ---------------------------------------------------------------------------------

#: the most frames an animation gets by default (longer episodes skip ticks evenly)
MAX_FRAMES = 150


def animation_writer(path: str | Path) -> str:
    """The matplotlib writer for an animation at ``path`` ("pillow" for .gif, "ffmpeg" for
    .mp4), or :class:`ReplayInputError` (``--gif``) for another extension or a missing
    ffmpeg: checked before the replay is loaded, not after."""
    from matplotlib import animation

    out = Path(path)
    suffix = out.suffix.lower()
    if suffix == ".gif":
        return "pillow"
    if suffix == ".mp4":
        if not animation.writers.is_available("ffmpeg"):
            raise ReplayInputError("an .mp4 needs ffmpeg, which is not installed here; write a .gif instead",
                                   file=out, key_path="--gif")
        return "ffmpeg"
    raise ReplayInputError("the animation must be a .gif or an .mp4", file=out, key_path="--gif")


def write_animation(doc: Mapping[str, Any], path: str | Path, every: int | None = None) -> tuple[Path, int]:
    """The arena of each arm and the behavior over time, as a GIF (Pillow) or an MP4
    (ffmpeg), through matplotlib's animation writers. Returns (path, frames written)."""
    from matplotlib import animation
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure
    from matplotlib.patches import Circle, Rectangle

    from .plotting import _behavior_axis

    out = Path(path)
    writer_name = animation_writer(out)
    eps = list(doc["episodes"])
    n = max(ep["ticks"] for ep in eps)
    step = max(1, int(every) if every else math.ceil(n / MAX_FRAMES))
    frames = list(range(0, n, step))
    if frames[-1] != n - 1:
        frames.append(n - 1)
    colors = ["tab:blue", "tab:orange", "tab:green", "tab:purple", "tab:brown", "tab:pink"]
    fig = Figure(figsize=(4.0 * len(eps), 6.2), dpi=80, layout="constrained")
    FigureCanvasAgg(fig)
    grid = fig.add_gridspec(2, len(eps), height_ratios=[1.6, 1])
    scene = doc.get("scene")
    r = float(doc["robot_radius"])
    # the robot kit's behavior codes (the paper's Figure 3 with the Khepera kit), then the
    # next free codes for any other module
    table = dict(doc.get("behavior_codes") or {})
    for ep in eps:
        for m in ep["modules"]:
            if m not in table:
                table[m] = max(table.values(), default=0) + 1
    dynamic = []
    for k, ep in enumerate(eps):
        ax = fig.add_subplot(grid[0, k])
        if scene:
            ax.add_patch(Rectangle((0, 0), scene["width"], scene["height"], fill=False, lw=2.5, ec="saddlebrown"))
            for x0, y0, x1, y1 in scene["walls"]:
                ax.plot([x0, x1], [y0, y1], color="saddlebrown", lw=2.5)
            gx, gy, gr = scene["goal"]
            ax.add_patch(Circle((gx, gy), gr, color="gold", alpha=0.35, lw=0))
            ax.plot([gx], [gy], "*", color="orange", ms=10)
            for cx, cy, cr in scene["cylinders"]:
                ax.add_patch(Circle((cx, cy), cr, fc="white", ec="0.3", lw=1.0))
            ax.set_xlim(-0.02, scene["width"] + 0.02)
            ax.set_ylim(-0.02, scene["height"] + 0.02)
        else:
            xs = [v for v in ep["x"] if v is not None]
            ys = [v for v in ep["y"] if v is not None]
            ax.set_xlim(min(xs) - 0.1, max(xs) + 0.1)
            ax.set_ylim(min(ys) - 0.1, max(ys) + 0.1)
        ax.set_aspect("equal")
        ax.set_title(f"{ep['arm']}: {ep['outcome']}", fontsize=9)
        ax.tick_params(labelsize=7)
        trail, = ax.plot([], [], color=colors[k % len(colors)], lw=1.4)
        body = Circle((ep["x"][0], ep["y"][0]), r, color="#1f4e99", zorder=5)
        ax.add_patch(body)
        nose, = ax.plot([], [], color="white", lw=1.5, zorder=6)
        r_obst = scene["obstacle_radius"] if scene else r
        obst = {name: Circle((0, 0), r_obst, color="0.15", zorder=4, visible=False) for name in ep["obstacles"]}
        for c in obst.values():
            ax.add_patch(c)
        tax = fig.add_subplot(grid[1, k])
        times = ep["t"]
        codes = [None if i is None else table[ep["modules"][i]] for i in ep["running"]]
        tax.step(times, [math.nan if c is None else c for c in codes], where="post",
                 color=colors[k % len(colors)], lw=1.2)
        _behavior_axis(tax, table)
        tax.set_xlabel("time (s)", fontsize=8)
        cursor = tax.axvline(times[0], color="black", lw=1.2)
        dynamic.append((ep, trail, body, nose, obst, cursor))
    title = fig.suptitle(f"{doc['scenario']}, seed {doc['seed']}: t = 0.0 s", fontsize=10)  # room for it
    # lay the figure out once: the frames only move artists, so the layout need not be redone
    fig.canvas.draw()
    fig.set_layout_engine("none")

    def draw(i: int) -> list[Any]:
        artists: list[Any] = [title]
        for ep, trail, body, nose, obst, cursor in dynamic:
            t = min(i, ep["ticks"] - 1)
            trail.set_data(ep["x"][:t + 1], ep["y"][:t + 1])
            x, y, h = ep["x"][t], ep["y"][t], ep["h"][t]
            body.center = (x, y)
            nose.set_data([x, x + r * math.cos(h)], [y, y + r * math.sin(h)])
            for name, c in obst.items():
                ox, oy = ep["obstacles"][name]["x"][t], ep["obstacles"][name]["y"][t]
                c.set_visible(ox is not None)
                if ox is not None:
                    c.center = (ox, oy)
            cursor.set_xdata([ep["t"][t], ep["t"][t]])
            artists += [trail, body, nose, cursor, *obst.values()]
        longest = max(eps, key=lambda e: e["ticks"])
        seed = "" if doc["seed"] is None else f", seed {doc['seed']}"
        title.set_text(f"{doc['scenario']}{seed}: t = {longest['t'][min(i, longest['ticks'] - 1)]:.1f} s")
        return artists

    dt = doc.get("control_step") or 0.1
    fps = max(1.0, min(20.0, 1.0 / (float(dt) * step) * 2))  # twice real time, at most 20 frames a second
    anim = animation.FuncAnimation(fig, draw, frames=frames, blit=False)
    out.parent.mkdir(parents=True, exist_ok=True)
    tmp = out.with_name(f".{out.stem}.tmp{out.suffix}")
    # the writers take any frame rate (Animation.save passes 1000 / interval); the stubs say int
    writer = animation.writers[writer_name](fps=fps)  # type: ignore[arg-type]
    anim.save(str(tmp), writer=writer)
    tmp.replace(out)
    return out, len(frames)
