"""Is the paper pen's aim (<= 2 % collisions) out of physical reach? A lookahead shield
over an arm, fed by the ground truth or by what the IR sensors give.

Every tick, before the world steps, the shield predicts the next ``--horizon`` seconds:
the robot under the command its arm chose (unicycle kinematics from the two wheel
speeds) and each moving robot at constant velocity. If the predicted gap to a moving
robot falls below ``--margin`` metres, the shield replaces the command with the
candidate whose predicted gap is largest; the arm never learns of it. Sources:

* ``truth``: the world's true poses (velocities from two consecutive ticks) and the
  layout's cylinders and walls, which a candidate must not come within contact of;
  with ``--sight M`` only moving robots within M metres of gap count (``--sight ir``:
  the IR sensors' presence range, about 35 mm), so the shield knows exactly what the IR
  sensors could see, the moment they could see it; with ``--delay K`` only once it has
  been in sight for more than K ticks (the sightings an estimate of its velocity needs). With
  ``--candidates all`` the candidates are nine commands (full speed ahead and back, stop,
  turns on the spot and four arcs); ``--candidates axis`` keeps full speed ahead and back.
* ``ir``: what the ``khepera-motion`` perception has — its fitted centre and velocity of
  the one obstacle it tracks (the IR-weighted centre of everything seen, placed with the
  odometry: ``MotionPerception.last_motion`` and its track), acting only when the fit
  says it moves (faster than ``moving_step``) and, with ``--flank DEG``, only when it is
  more than DEG off the heading. Ahead is ruled out while a front sensor reads above the
  near threshold, back while a rear one does. Candidates: full speed ahead and back
  (``--ir-candidates axis``, the default), or the nine (``all``; a spin or a stop is
  never ruled out).
* ``ir-tracks`` / ``ir-fit``: one track per run of neighbouring sensors that see
  something, placed at the readings' weighted centre or at the disc whose noiseless
  readings best match them (:meth:`Shield.tracks_choice`), the same gates and
  candidates as ``ir``.
* ``ir-pf``: a particle filter per body (:class:`ParticleTracker`) over its world-frame
  position and velocity, from the raw IR readings and the odometry: a constant-velocity
  motion model, each particle scored by how well a disc there explains the eight
  readings (the known walls and the other tracks explaining the rest), so a body in a
  blind sector between the sensors is kept where it can be; each track acts at its
  particles' mean position and velocity, with the same gates and candidates as ``ir``.

A perfect-information shield bounds what any controller with these wheels can do; the
IR shields are how much of that a controller acting on these sensors gets. With
``--estimate ir,ir-tracks,ir-fit,ir-pf`` it also prints how far off each estimate's centre and
velocity are while a moving robot is in IR range. The shield
reaches into the episode (it wraps ``Episode._world_step``): a probe, not an arm.

Run: ``.venv/bin/python benchmarks/escape_lookahead.py --scenarios paper,crossing
--source truth --trials 200 [--seed S]``. Trials are those of ``bayesarb compare
SCENARIO --trials N [--seed S]`` (``--seed`` replaces the scenario's seed, as there).
"""

from __future__ import annotations

import argparse
import math
import sys
from pathlib import Path
from typing import Any

import numpy as np
from bayesarb_khepera.motion_perception import ir_distance, sighting_centre
from bayesarb_khepera.tracking import (ParticleTracker, escape, fit_grid, min_gap, moving_tracks, predict,
                                       ring_neighbours, ring_runs)

ROOT = Path(__file__).resolve().parents[1]
#: ir-tracks / ir-fit: metres a body may move between ticks and stay the same one; ticks
#: its velocity is fitted over
TRACK_GATE = 0.03
TRACK_SPAN = 8


def _slope(track: list[tuple[float, float]]) -> tuple[float, float]:
    """Least-squares velocity (per tick) through equally spaced points."""
    n = len(track)
    ts = np.arange(n) - (n - 1) / 2
    pts = np.asarray(track)
    return float(ts @ pts[:, 0] / (ts @ ts)), float(ts @ pts[:, 1] / (ts @ ts))


def _fitted_centre(ir: np.ndarray, run_: np.ndarray, body: float, radius: float) -> tuple[float, float]:
    """ir-fit: the grid's centre whose readings best match (least squares) the run's
    sensors and their two neighbours around the ring."""
    cx, cy, expected = fit_grid(body, radius)
    idx = ring_neighbours(run_)
    j = int(np.argmin(((expected[:, idx] - ir[idx][None, :]) ** 2).sum(axis=1)))
    return float(cx[j]), float(cy[j])


def perceived(p: Any, heading: float, dt: float) -> tuple[tuple[float, float], tuple[float, float]] | None:
    """The ``khepera-motion`` perception's one track, in the world: its last centre and
    its fitted velocity (m/s; ``last_motion`` is per tick in the robot frame), or ``None``
    while it has no estimate."""
    motion = getattr(p, "last_motion", None)
    if motion is None or not p._track:
        return None
    speed, course = motion
    return (p._track[-1][1], p._track[-1][2]), (speed * math.cos(course + heading) / dt,
                                                speed * math.sin(course + heading) / dt)


def static_gap(path: list[tuple[float, float]], cylinders: list[tuple[float, float, float]], width: float,
               height: float, radius: float) -> float:
    gap = math.inf
    for px, py in path:
        for cx, cy, r in cylinders:
            gap = min(gap, math.hypot(px - cx, py - cy) - r - radius)
        gap = min(gap, px - radius, width - px - radius, py - radius, height - py - radius)
    return gap


class Shield:
    """Wraps one episode's world step (see the module docstring)."""

    def __init__(self, episode: Any, source: str, candidates: str, horizon: float, margin: float,
                 flank: float, sight: float = math.inf, delay: int = 0) -> None:
        c = episode.controller
        s = c.scenario
        self.episode, self.source, self.margin = episode, source, margin
        self.flank = math.radians(flank)
        self.sight, self.delay = sight, delay
        self.in_sight: dict[str, int] = {}
        self.dt = float(s.control_step)
        self.steps = max(1, int(round(horizon / self.dt)))
        self.axle = float(s.robot.wheel_distance)
        self.radius = 0.5 * float(s.robot.diameter)
        self.contact = self.radius + 0.5 * max((m.diameter for m in episode.layout.moving), default=0.07)
        self.width, self.height = float(s.arena.width), float(s.arena.height)
        self.cylinders = [(k.x, k.y, k.radius) for k in episode.layout.cylinders]
        vm = float(s.robot.max_speed)
        full = [(vm, vm), (-vm, -vm)]
        self.candidates = full if candidates == "axis" else full + [
            (0.0, 0.0), (-0.5 * vm, 0.5 * vm), (0.5 * vm, -0.5 * vm), (vm, 0.3 * vm), (0.3 * vm, vm),
            (-vm, -0.3 * vm), (-0.3 * vm, -vm)]
        self.perception = c.perception
        self.near = float(getattr(c.perception, "near_threshold", 120.0))
        self.front = list(getattr(c.perception, "near_sensors", [1, 2, 3, 4]))
        self.previous: dict[str, Any] | None = None
        self.tracks: list[list[tuple[float, float]]] = []
        self.readings: dict[str, np.ndarray] | None = None
        self.fired = 0
        self.pf: ParticleTracker | None = None
        if source == "ir-pf":
            w, h = self.width, self.height
            walls = [(0.0, 0.0, w, 0.0), (w, 0.0, w, h), (w, h, 0.0, h), (0.0, h, 0.0, 0.0)]
            walls += [(a[0], a[1], b[0], b[1]) for a, b in s.arena.walls]
            rng = np.random.default_rng(np.random.SeedSequence([episode.seed, 7]))
            self.pf = ParticleTracker(c.perception.body_radius, c.perception.obstacle_radius,
                                      c.perception.presence_threshold, self.dt, w, h, np.array(walls, dtype=float),
                                      rng)
        self._choose = {"truth": self.truth_choice, "ir": self.ir_choice, "ir-tracks": self.tracks_choice,
                        "ir-fit": self.tracks_choice, "ir-pf": self.pf_choice, "none": lambda _: None}[source]
        self._step, self._perceive = episode._world_step, episode._perceive
        episode._world_step, episode._perceive = self.step, self.perceive

    def perceive(self, readings: dict[str, np.ndarray], previous: str | None, **kw: Any) -> Any:
        self.readings = readings
        return self._perceive(readings, previous, **kw)

    def step(self, command: Any) -> Any:
        from bayesarb.interfaces import MotorCommand

        chosen = self._choose(command)
        if chosen is not None:
            command = MotorCommand(*chosen)
            self.episode.command = command
            self.fired += 1
        return self._step(command)

    def truth_choice(self, command: Any) -> tuple[float, float] | None:
        obs = self.episode.observation
        r = obs.robot
        prev, self.previous = self.previous, dict(obs.obstacles)
        if prev is None:
            return None
        for n, o in obs.obstacles.items():
            within = math.hypot(o.x - r.x, o.y - r.y) - self.contact <= self.sight
            self.in_sight[n] = self.in_sight.get(n, 0) + 1 if within else 0
        others = [(o.x, o.y, (o.x - prev[n].x) / self.dt, (o.y - prev[n].y) / self.dt)
                  for n, o in obs.obstacles.items() if n in prev and self.in_sight[n] > self.delay]

        def gaps(left: float, right: float) -> tuple[float, float]:
            path = predict(r.x, r.y, r.heading, left, right, self.axle, self.steps, self.dt)
            return min_gap(path, others, self.dt, self.contact), static_gap(path, self.cylinders, self.width,
                                                                           self.height, self.radius)

        if gaps(command.left, command.right)[0] >= self.margin:
            return None
        return max(self.candidates, key=lambda cand: min(gaps(*cand)))

    def tracks_choice(self, command: Any) -> tuple[float, float] | None:
        """Each run of neighbouring sensors that see something is one body, placed in the
        world with the odometry: ``ir-tracks`` puts its centre at ``body_radius`` + IR
        distance + ``obstacle_radius`` along the readings' weighted axis, ``ir-fit`` at the
        disc (``obstacle_radius``) whose noiseless readings, through the IR sensors' two
        rays at ±7.5° (their defaults), best match the run's and its two neighbours' (a
        grid of 3° by 2 mm). A body is matched to last tick's nearest within
        ``TRACK_GATE``; its velocity is the least-squares slope over its last
        ``TRACK_SPAN`` ticks (three at least); those faster than ``moving_step`` per tick
        are the moving ones."""
        p, readings = self.perception, self.readings
        if readings is None:
            return None
        x, y, h = (float(v) for v in readings["odometry"])
        ir = np.asarray(readings["ir"], dtype=float)
        place = _fitted_centre if self.source == "ir-fit" else sighting_centre
        c, s_ = math.cos(h), math.sin(h)
        tracks = []
        for run_ in ring_runs(ir > p.presence_threshold):
            lx, ly = place(ir, run_, p.body_radius, p.obstacle_radius)
            body = (x + lx * c - ly * s_, y + lx * s_ + ly * c)
            near = min(self.tracks, key=lambda t: math.dist(t[-1], body), default=None)
            hist = near + [body] if near is not None and math.dist(near[-1], body) < TRACK_GATE else [body]
            tracks.append(hist[-TRACK_SPAN:])
        self.tracks = tracks
        others = []
        for t in tracks:
            if len(t) < 3:
                continue
            vx, vy = _slope(t)
            bearing = abs(math.remainder(math.atan2(t[-1][1] - y, t[-1][0] - x) - h, 2 * math.pi))
            if math.hypot(vx, vy) > p.moving_step and bearing > self.flank:
                others.append((t[-1][0], t[-1][1], vx / self.dt, vy / self.dt))
        if not others:
            return None
        return self._escape(command, x, y, h, ir, others)

    def pf_choice(self, command: Any) -> tuple[float, float] | None:
        """ir-pf: the particle filter's tracks (:class:`ParticleTracker`), each at its
        particles' mean position and velocity once three ticks old; the same gates
        (faster than ``moving_step`` per tick, ``--flank``) and escape as ``ir-fit``."""
        p, readings = self.perception, self.readings
        if readings is None or self.pf is None:
            return None
        ir = np.asarray(readings["ir"], dtype=float)
        x, y, h = (float(v) for v in readings["odometry"])
        others = moving_tracks(self.pf.update(ir, readings["odometry"]), x, y, h, self.dt, p.moving_step, self.flank)
        if not others:
            return None
        return self._escape(command, x, y, h, ir, others)

    def _escape(self, command: Any, x: float, y: float, h: float, ir: np.ndarray,
                others: list[tuple[float, float, float, float]]) -> tuple[float, float] | None:
        return escape((command.left, command.right), x, y, h, others, self.candidates, axle=self.axle,
                      steps=self.steps, dt=self.dt, contact=self.contact, margin=self.margin,
                      front_clear=bool(ir[self.front].max() < self.near), rear_clear=bool(ir[[6, 7]].max() < self.near))

    def ir_choice(self, command: Any) -> tuple[float, float] | None:
        p, readings = self.perception, self.readings
        if readings is None:
            return None
        x, y, h = (float(v) for v in readings["odometry"])
        seen = perceived(p, h, self.dt)
        if seen is None or p.last_motion[0] <= p.moving_step:
            return None
        (ox, oy), (vx, vy) = seen
        if abs(math.remainder(math.atan2(oy - y, ox - x) - h, 2 * math.pi)) <= self.flank:
            return None
        return self._escape(command, x, y, h, np.asarray(readings["ir"], dtype=float), [(ox, oy, vx, vy)])


def run(scenario: Any, arm: str, source: str, candidates: str, horizon: float, margin: float, flank: float,
        seeds: list[int], sight: float = math.inf, delay: int = 0) -> dict[str, Any]:
    from bayesarb.arms import build_arm
    from bayesarb.plugins import get_host

    ctrl = build_arm(scenario, arm, get_host())
    counts = {"success": 0, "collision": 0, "timeout": 0}
    times, fired = [], 0
    for seed in seeds:
        episode = ctrl.start(seed, detail=False)
        shield = Shield(episode, source, candidates, horizon, margin, flank, sight, delay) if source != "none" else None
        result = episode.step()
        while result.outcome is None:
            result = episode.step()
        counts[result.outcome] = counts.get(result.outcome, 0) + 1
        if result.outcome == "success":
            times.append(episode.ticks * float(scenario.control_step))
        fired += shield.fired if shield is not None else 0
    return {**counts, "time": float(np.mean(times)) if times else float("nan"), "fired": fired}


def estimate_error(scenario: Any, arm: str, seeds: list[int], source: str = "ir") -> dict[str, Any]:
    """On every tick a moving robot has been within the IR presence range for three ticks
    or more and the estimate has it (no shield acts): the distance from the estimated
    centre to the robot's true centre, and from the estimated velocity to the true one
    (from the poses one tick apart). ``source``: ``ir``, the ``khepera-motion``
    perception's one track; ``ir-tracks`` / ``ir-fit``, the shield's track nearest the
    robot, once it holds three ticks; ``ir-pf``, the filter's track whose mean is nearest
    the robot, once three ticks old."""
    from bayesarb.arms import build_arm
    from bayesarb.plugins import get_host

    ctrl = build_arm(scenario, arm, get_host())
    p, dt, reach = ctrl.perception, float(scenario.control_step), ir_range(scenario)
    position, velocity, speed = [], [], []
    for seed in seeds:
        episode = ctrl.start(seed, detail=False)
        # a shield that never acts (margin -inf) keeps the readings and its tracks
        shield = Shield(episode, source, "axis", 1.0, -math.inf, 0.0)
        contact, in_sight = shield.contact, dict.fromkeys(episode.observation.obstacles, 0)
        seen_at = dict(episode.observation.obstacles)  # the bodies when the readings were taken
        result = episode.step()
        while result.outcome is None:
            r, after = result.before, episode.observation
            for n, o in seen_at.items():
                in_sight[n] = in_sight[n] + 1 if math.hypot(o.x - r.x, o.y - r.y) - contact <= reach else 0
                if in_sight[n] < 3 or shield.readings is None:
                    continue
                if source == "ir":
                    seen = perceived(p, float(shield.readings["odometry"][2]), dt)
                    if seen is None:
                        continue
                    centre, (ex, ey) = seen
                elif shield.pf is not None:
                    near = min(shield.pf.tracks, key=lambda t: math.dist(t.mean[:2], (o.x, o.y)), default=None)
                    if near is None or near.age < 3:
                        continue
                    centre, (ex, ey) = tuple(near.mean[:2]), near.mean[2:]
                else:
                    track = min(shield.tracks, key=lambda t: math.dist(t[-1], (o.x, o.y)), default=[])
                    if len(track) < 3:
                        continue
                    centre = track[-1]
                    ex, ey = (v / dt for v in _slope(track))
                vx, vy = (after.obstacles[n].x - o.x) / dt, (after.obstacles[n].y - o.y) / dt
                position.append(math.dist(centre, (o.x, o.y)))
                velocity.append(math.hypot(ex - vx, ey - vy))
                speed.append(math.hypot(ex, ey))
            seen_at = dict(after.obstacles)
            result = episode.step()
    q = lambda v: (float(np.median(v)), float(np.percentile(v, 90))) if v else (math.nan, math.nan)  # noqa: E731
    return {"ticks": len(position), "position": q(position), "velocity": q(velocity),
            "speed": float(np.median(speed)) if speed else math.nan}


def ir_range(scenario: Any) -> float:
    """The gap (metres) at which a noiseless IR reading reaches the scenario's
    ``presence_threshold`` (default 100: about 35 mm)."""
    threshold = float((scenario.controller.perception_params or {}).get("presence_threshold", 100.0))
    return float(ir_distance(np.array(threshold)))


def main() -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--scenarios", default="paper", help="comma-separated names under scenarios/")
    p.add_argument("--arm", default="motion-noevade",
                   help="the arm under the shield (default: the motion model without its own evade)")
    p.add_argument("--source", default="truth,ir,none",
                   help="comma-separated: truth, ir, ir-tracks, ir-fit, ir-pf, none (no shield)")
    p.add_argument("--candidates", choices=("all", "axis"), default="all", help="the truth shield's commands")
    p.add_argument("--ir-candidates", choices=("all", "axis"), default="axis",
                   help="the IR shields' commands (a move ahead needs the front sensors clear, back the rear)")
    p.add_argument("--horizon", type=float, default=1.0, help="seconds predicted")
    p.add_argument("--margin", type=float, default=0.01, help="metres of predicted gap below which it acts")
    p.add_argument("--flank", type=float, default=0.0, help="the IR shield ignores obstacles within DEG of the heading")
    p.add_argument("--sight", default="inf",
                   help="metres of gap within which the truth shield knows a moving robot; 'ir': the IR "
                        "sensors' presence range (the gap at which a reading reaches presence_threshold)")
    p.add_argument("--delay", type=int, default=0,
                   help="ticks a moving robot must have been within --sight before the truth shield knows it")
    p.add_argument("--estimate", nargs="?", const="ir", default="",
                   help="also how far off the estimated centre and velocity are: comma-separated ir "
                        "(khepera-motion's, the default), ir-tracks, ir-fit, ir-pf")
    p.add_argument("--trials", type=int, default=200)
    p.add_argument("--seed", type=int, default=None, help="base seed (default: the scenario's)")
    args = p.parse_args()
    from bayesarb.experiment import trial_seeds
    from bayesarb.scenario import load_scenario

    print(f"arm {args.arm}, {args.trials} trials per scenario (bayesarb compare's seeds), horizon "
          f"{args.horizon} s, margin {args.margin} m, truth candidates {args.candidates}, IR candidates "
          f"{args.ir_candidates}, truth sight "
          f"{args.sight}, delay {args.delay}, IR flank {args.flank}°")
    print(f"{'scenario':<22}{'seed':>6}  {'shield':<9}{'success':>8}{'collision':>11}{'timeout':>9}"
          f"{'time':>8}{'acted':>8}")
    for name in args.scenarios.split(","):
        s = load_scenario(ROOT / "scenarios" / f"{name}.yaml")
        base = int(s.seed) if args.seed is None else args.seed
        seeds = trial_seeds(base, args.trials)
        sight = ir_range(s) if args.sight == "ir" else float(args.sight)
        for source in args.source.split(","):
            cands = args.candidates if source == "truth" else args.ir_candidates
            r = run(s, args.arm, source, cands, args.horizon, args.margin, args.flank, seeds, sight,
                    args.delay)
            time = f"{r['time']:>7.1f}s" if r["success"] else f"{'-':>8}"
            print(f"{name:<22}{base:>6}  {source:<9}{r['success']:>8}{r['collision']:>11}{r['timeout']:>9}"
                  f"{time}{r['fired']:>8}", flush=True)
        for est in args.estimate.split(",") if args.estimate else []:
            e = estimate_error(s, args.arm, seeds, est)
            print(f"{'':<22}{'':>6}  {est} estimate of a moving robot in IR range for 3+ ticks, "
                  f"{e['ticks']} ticks: centre off by {e['position'][0]:.3f} m median ({e['position'][1]:.3f} p90), "
                  f"velocity by {e['velocity'][0]:.3f} m/s ({e['velocity'][1]:.3f}); its speed {e['speed']:.3f} m/s "
                  f"median", flush=True)
    return 0


if __name__ == "__main__":
    sys.exit(main())
