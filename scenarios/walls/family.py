"""A randomized family of pens with inner walls, and which trials have a path to the light.

Generate a family (every pen a scenario file; the numbers come from ``--seed`` alone)::

    python scenarios/walls/family.py generate --seed 1 --count 4 --prefix tune --out scenarios/walls
    python scenarios/walls/family.py generate --seed 900 --count 10 --prefix heldout --out scenarios/walls/heldout

Each pen is 1.2 m square with the goal light in the north-east corner, the robot starting
in the south-west, four random cylinders and two or three inner-wall features drawn from

* ``stub``: a wall from an outer wall into the pen;
* ``door``: a wall across the pen with one gap (a door 0.16-0.26 m wide);
* ``corridor``: two parallel walls 0.16-0.22 m apart;
* ``bend``: an L of two walls sharing a corner.

A pen is kept only if the robot's body (plus 2 cm on either side) can get from the start area to the
lit area past the walls (a 1 cm grid, 8-connected). Cylinders are drawn anew for every
trial and may close a door; ``paths`` tells, trial by trial, whether a path exists::

    python scenarios/walls/family.py paths results/walls/tune_0   # summary.json + trials.jsonl

prints, per arm, successes among the trials with a path, and collisions.
"""

from __future__ import annotations

import argparse
import json
import math
import sys
from pathlib import Path

import numpy as np

SIZE = 1.2
GOAL = (1.05, 1.05, 0.12)
START = ((0.08, 0.32), (0.08, 0.32))
CELL = 0.01
MARGIN = 0.02


def _seg_distance(px: np.ndarray, py: np.ndarray, a: tuple[float, float], b: tuple[float, float]) -> np.ndarray:
    ax, ay = a
    ex, ey = b[0] - ax, b[1] - ay
    ee = ex * ex + ey * ey
    t = np.clip(((px - ax) * ex + (py - ay) * ey) / ee, 0.0, 1.0) if ee > 0 else np.zeros_like(px)
    return np.hypot(px - ax - t * ex, py - ay - t * ey)


def free_grid(walls: list, cylinders: list, radius: float, size: float = SIZE) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Cell centres (x, y) and whether the body's centre may be there (clear of the pen's
    walls, the inner walls and the cylinders by ``radius + MARGIN``)."""
    c = np.arange(CELL / 2, size, CELL)
    px, py = np.meshgrid(c, c, indexing="ij")
    clear = radius + MARGIN
    free = (px > clear) & (py > clear) & (px < size - clear) & (py < size - clear)
    for a, b in walls:
        free &= _seg_distance(px, py, tuple(a), tuple(b)) > clear
    for x, y, r in cylinders:
        free &= np.hypot(px - x, py - y) > r + clear
    return px, py, free


def reachable(walls: list, cylinders: list, start: tuple[float, float], radius: float,
              goal: tuple[float, float, float] = GOAL, size: float = SIZE) -> bool:
    """Whether the body can get from ``start`` into the lit area (its centre within the goal radius)."""
    from scipy import ndimage

    px, py, free = free_grid(walls, cylinders, radius, size)
    labels, _ = ndimage.label(free, structure=np.ones((3, 3)))
    i, j = min(int(start[0] / CELL), len(px) - 1), min(int(start[1] / CELL), len(px) - 1)
    if labels[i, j] == 0:  # the start cell's centre is a little too close: its free neighbours
        near = labels[max(i - 1, 0):i + 2, max(j - 1, 0):j + 2]
        found = set(near[near > 0].tolist())
    else:
        found = {int(labels[i, j])}
    lit = np.hypot(px - goal[0], py - goal[1]) <= goal[2]
    return any(bool(np.any(lit & (labels == k))) for k in found)


def _feature(kind: str, rng: np.random.Generator) -> list:
    u = lambda lo, hi: float(rng.uniform(lo, hi))  # noqa: E731
    if kind == "stub":
        side = rng.integers(4)
        at, length = u(0.4, 0.8), u(0.3, 0.65)
        return [[[at, 0.0], [at, length]], [[SIZE, at], [SIZE - length, at]], [[at, SIZE], [at, SIZE - length]],
                [[0.0, at], [length, at]]][side]
    if kind == "door":
        horizontal, at = bool(rng.integers(2)), u(0.45, 0.75)
        door, where = u(0.16, 0.26), u(0.15, 0.85)
        lo, hi = max(where - door / 2, 0.0), min(where + door / 2, SIZE)
        parts = [(0.0, lo), (hi, SIZE)]
        return [[[p, at], [q, at]] if horizontal else [[at, p], [at, q]] for p, q in parts if q - p > 0.02]
    if kind == "corridor":
        horizontal, at, gap = bool(rng.integers(2)), u(0.45, 0.7), u(0.16, 0.22)
        lo, hi = u(0.3, 0.5), u(0.75, 0.95)
        return [[[lo, y], [hi, y]] if horizontal else [[y, lo], [y, hi]] for y in (at, at + gap)]
    # bend: an L
    cx, cy = u(0.45, 0.75), u(0.45, 0.75)
    lx, ly = u(0.2, 0.35) * (1 if rng.integers(2) else -1), u(0.2, 0.35) * (1 if rng.integers(2) else -1)
    return [[[cx, cy], [min(max(cx + lx, 0.02), SIZE - 0.02), cy]], [[cx, cy], [cx, min(max(cy + ly, 0.02), SIZE - 0.02)]]]


def _walls_of(features: list) -> list:
    out = []
    for f in features:
        out += f if isinstance(f[0][0], list) else [f]
    return out


def _clear_of_ends(walls: list) -> bool:
    """No wall reaches into the start area or near the goal light."""
    for a, b in walls:
        for (x0, x1), (y0, y1), pad in ((START[0], START[1], 0.06), ((0.93, 1.2), (0.93, 1.2), 0.0)):
            xs = np.linspace(a[0], b[0], 50)
            ys = np.linspace(a[1], b[1], 50)
            if np.any((xs > x0 - pad) & (xs < x1 + pad) & (ys > y0 - pad) & (ys < y1 + pad)):
                return False
    return True


def generate(seed: int, count: int, prefix: str, out: Path, radius: float = 0.035) -> list[Path]:
    rng = np.random.default_rng(seed)
    kinds = ("stub", "door", "corridor", "bend")
    written = []
    while len(written) < count:
        chosen = [str(k) for k in rng.choice(kinds, size=int(rng.integers(2, 4)), replace=True)]
        walls = _walls_of([_feature(k, rng) for k in chosen])
        walls = [[[round(v, 3) for v in a], [round(v, 3) for v in b]] for a, b in walls]
        if not _clear_of_ends(walls) or not reachable(walls, [], (0.2, 0.2), radius):
            continue
        name = f"{prefix}_{len(written)}"
        path = out / f"{name}.yaml"
        path.write_text(_scenario_text(name, seed, len(written), chosen, walls, path.as_posix()))
        written.append(path)
    return written


def _scenario_text(name: str, family_seed: int, k: int, kinds: list[str], walls: list, where: str) -> str:
    wall_lines = "\n".join(f"    - {json.dumps(w)}" for w in walls)
    return f"""# Generated by scenarios/walls/family.py (family seed {family_seed}, pen {k}): {', '.join(kinds)}.
# The paper's robot, models and 5% noise; cone IR sensing and the guard sensors keep it
# off walls. Compare with:
#   bayesarb compare {where} --arms baseline,proposed,walls --trials 200
name: {name}
description: 1.2 m pen with inner walls ({', '.join(kinds)}), 4 random cylinders, goal light in the north-east corner.
world: kinematic
seed: {1000 * family_seed + k}
arena:
  width: {SIZE}
  height: {SIZE}
  walls:
{wall_lines}
static_obstacles:
  count: 4
  radius: 0.03
  min_gap: 0.12
  region: {{x: [0.1, 1.1], y: [0.1, 1.1]}}
goal: {{x: {GOAL[0]}, y: {GOAL[1]}, radius: {GOAL[2]}, light_height: 0.5}}
robot:
  start: {{x: [{START[0][0]}, {START[0][1]}], y: [{START[1][0]}, {START[1][1]}]}}
  max_speed: 0.1
noise: 0.05
time_limit: 120
control_step: 0.1
sensors:
  ir: {{params: {{cone: true, aperture_deg: 22.5}}}}
controller:
  behavior_network: bayesarb:paper_bn
  bayesian_network: bayesarb:paper_bayes
  engine: exact
  dynamics: maes
  perception: khepera
  perception_params:
    near_threshold: 120
    near_sensors: [1, 2, 3, 4]
    guard_sensors: [0, 5]      # the side sensors see a collision coming only when very close
    guard_threshold: 900
    near_light_level: 100
    shade_level: 1024
"""


def paths(results: Path) -> dict:
    """Per arm: trials, trials with a path, successes among them, collisions (all trials)."""
    sys.path.insert(0, str(Path(__file__).resolve().parents[2] / "framework"))
    from bayesarb.scenario import load_scenario, sample_layout

    summary = json.loads((results / "summary.json").read_text())
    scenario = load_scenario(summary["scenario_file"]) if "scenario_file" in summary else None
    if scenario is None:
        raise SystemExit(f"{results}/summary.json does not name its scenario file")
    walls = [list(map(list, w)) for w in scenario.arena.walls]
    radius = scenario.robot.diameter / 2
    cache: dict[int, bool] = {}
    out: dict[str, dict[str, int]] = {}
    for line in (results / "trials.jsonl").read_text().splitlines():
        t = json.loads(line)
        s = t["summary"]
        seed = int(s["seed"])
        if seed not in cache:
            lay = sample_layout(scenario, seed)
            cache[seed] = reachable(walls, [(c.x, c.y, c.radius) for c in lay.cylinders], lay.robot[:2], radius,
                                    (scenario.goal.x, scenario.goal.y, scenario.goal.radius), scenario.arena.width)
        row = out.setdefault(t["arm"], {"trials": 0, "with_path": 0, "success_with_path": 0, "collisions": 0,
                                        "wall_collisions": 0})
        row["trials"] += 1
        row["with_path"] += cache[seed]
        row["success_with_path"] += cache[seed] and s["outcome"] == "success"
        row["collisions"] += s["outcome"] == "collision"
        row["wall_collisions"] += s["outcome"] == "collision" and str(s.get("collided_with", "")).startswith("wall")
    return out


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    sub = parser.add_subparsers(dest="command", required=True)
    g = sub.add_parser("generate")
    g.add_argument("--seed", type=int, required=True)
    g.add_argument("--count", type=int, required=True)
    g.add_argument("--prefix", required=True)
    g.add_argument("--out", type=Path, required=True)
    p = sub.add_parser("paths")
    p.add_argument("results", type=Path, nargs="+")
    args = parser.parse_args(argv)
    if args.command == "generate":
        args.out.mkdir(parents=True, exist_ok=True)
        for path in generate(args.seed, args.count, args.prefix, args.out):
            print(path)
        return 0
    total: dict[str, dict[str, int]] = {}
    for results in args.results:
        for arm, row in paths(results).items():
            acc = total.setdefault(arm, dict.fromkeys(row, 0))
            for k, v in row.items():
                acc[k] += v
    for arm, row in total.items():
        rate = row["success_with_path"] / row["with_path"] if row["with_path"] else float("nan")
        print(f"{arm:12s} trials {row['trials']:4d}  with a path {row['with_path']:4d}  "
              f"success where a path exists {row['success_with_path']:4d} ({100 * rate:.1f}%)  "
              f"collisions {row['collisions']} (walls {row['wall_collisions']})")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
