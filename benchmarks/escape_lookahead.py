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
from bayesarb_khepera.sensors import SENSOR_ANGLES_DEG

ROOT = Path(__file__).resolve().parents[1]
#: the IR sensors in angular order around the ring (left, front, right, rear), and each
#: sensor's angle from the heading by index (radians)
_RING = (0, 1, 2, 3, 4, 5, 7, 6)
_SENSOR_ANGLES = np.radians(SENSOR_ANGLES_DEG)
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


#: each sensor's two rays (sensor by sensor, at ±7.5° off its axis: the IR sensors'
#: default two rays in ±15°): their angles from the heading
_RAY_AXIS = np.repeat(_SENSOR_ANGLES, 2)
_RAY_ANGLES = _RAY_AXIS + np.tile(np.radians([-7.5, 7.5]), 8)


def _ray_discs(px: np.ndarray, py: np.ndarray, c: np.ndarray, s: np.ndarray, cx: np.ndarray, cy: np.ndarray,
               r: float) -> np.ndarray:
    """:func:`bayesarb_kinematic.geometry._ray_disc` (the world's ray cast) on arrays that
    broadcast: the distance along each ray from ``p`` along ``(c, s)`` to the disc of
    radius ``r`` at ``(cx, cy)``; 0 from inside it, ``inf`` where it misses."""
    qx, qy = px - cx, py - cy
    b = qx * c + qy * s
    disc = b * b - (qx * qx + qy * qy - r * r)
    root = np.sqrt(np.maximum(disc, 0.0))
    hit, far = -b - root, -b + root
    return np.where(disc < 0.0, np.inf, np.where(hit >= 0.0, hit, np.where(far >= 0.0, 0.0, np.inf)))


def _disc_readings(cx: np.ndarray, cy: np.ndarray, body: float, radius: float) -> np.ndarray:
    """The eight noiseless readings ``(n, 8)`` a disc of ``radius`` centred at each
    robot-frame ``(cx, cy)`` gives: each sensor's two rays from the rim (``body``), the
    nearer hit through the IR curve."""
    from bayesarb_khepera.sensors import ir_response

    d = _ray_discs(body * np.cos(_RAY_AXIS), body * np.sin(_RAY_AXIS), np.cos(_RAY_ANGLES),
                   np.sin(_RAY_ANGLES), np.asarray(cx)[:, None], np.asarray(cy)[:, None], radius)
    return ir_response(d).reshape(len(d), 8, 2).max(axis=2)


_FIT_GRIDS: dict[tuple[float, float], tuple[np.ndarray, np.ndarray, np.ndarray]] = {}


def _fit_grid(body: float, radius: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Candidate centres (robot frame: every 3° around, 0-50 mm of gap in 2 mm steps) and
    the eight noiseless readings a disc of ``radius`` there gives (:func:`_disc_readings`)."""
    key = (body, radius)
    if key not in _FIT_GRIDS:
        bearing, reach = np.meshgrid(np.radians(np.arange(-180.0, 180.0, 3.0)),
                                     body + radius + np.arange(0.0, 0.052, 0.002), indexing="ij")
        cx, cy = (reach * np.cos(bearing)).ravel(), (reach * np.sin(bearing)).ravel()
        _FIT_GRIDS[key] = (cx, cy, _disc_readings(cx, cy, body, radius))
    return _FIT_GRIDS[key]


def _ring_neighbours(run_: np.ndarray) -> list[int]:
    """The run's sensors and their two neighbours around the ring, in index order."""
    ks = [_RING.index(int(i)) for i in run_]
    return sorted({_RING[(k + d) % 8] for k in ks for d in (-1, 0, 1)})


def _fitted_centre(ir: np.ndarray, run_: np.ndarray, body: float, radius: float) -> tuple[float, float]:
    """ir-fit: the grid's centre whose readings best match (least squares) the run's
    sensors and their two neighbours around the ring."""
    cx, cy, expected = _fit_grid(body, radius)
    idx = _ring_neighbours(run_)
    j = int(np.argmin(((expected[:, idx] - ir[idx][None, :]) ** 2).sum(axis=1)))
    return float(cx[j]), float(cy[j])


def _runs(seen: np.ndarray) -> list[np.ndarray]:
    """Sensor indices of each run of neighbours (around the ring) that see something."""
    order = list(_RING)
    if all(seen[i] for i in order):
        return [np.array(order)]
    start = next(k for k in range(len(order)) if not seen[order[k]])
    ring = order[start + 1:] + order[:start + 1]
    runs, cur = [], []
    for i in ring:
        if seen[i]:
            cur.append(i)
        elif cur:
            runs.append(np.array(cur))
            cur = []
    if cur:
        runs.append(np.array(cur))
    return runs


#: ir-pf: particles per track; the readings' noise (a Gaussian's standard deviation, a
#: soft stand-in for the sensors' uniform ±5 % of full scale) and the likelihood's floor
#: per sensor (so no reading kills every particle); per tick, the velocity's turn
#: (radians) and its random change (m/s); the largest speed (m/s) and the share of a new
#: track's particles that stand still; the readings above what is explained (IR value)
#: that start a track; ticks a track may go unsupported, and its largest spread (metres),
#: before it is dropped; metres within which two tracks are one
PF_PARTICLES = 500
PF_SIGMA = 40.0
PF_FLOOR = 1e-3
PF_TURN = 0.1
PF_ACCEL = 0.002
PF_SPEED = 0.07
PF_STILL = 0.2
PF_SPAWN = 150.0
PF_FORGET = 20
PF_SPREAD = 0.05
PF_MERGE = 0.02
#: metres: the jitter each particle's position gets after resampling (against depletion)
PF_JITTER = 0.0005


def _wall_readings(x: float, y: float, h: float, body: float, segments: np.ndarray) -> np.ndarray:
    """The eight noiseless readings the known walls (``segments``: ``(S, 4)`` rows of
    ax, ay, bx, by in the world) give a robot at ``(x, y, h)``: each sensor's two rays
    from the rim, the nearer hit through the IR curve (as the world casts them)."""
    from bayesarb_khepera.sensors import ir_response

    px, py = x + body * np.cos(h + _RAY_AXIS), y + body * np.sin(h + _RAY_AXIS)
    c, s = np.cos(h + _RAY_ANGLES)[:, None], np.sin(h + _RAY_ANGLES)[:, None]
    ex, ey = segments[:, 2] - segments[:, 0], segments[:, 3] - segments[:, 1]
    wx, wy = segments[:, 0] - px[:, None], segments[:, 1] - py[:, None]
    denom = c * ey - s * ex
    with np.errstate(divide="ignore", invalid="ignore"):
        dist = (wx * ey - wy * ex) / denom
        t = (wx * s - wy * c) / denom
    dist = np.where((denom != 0.0) & (dist >= 0.0) & (t >= 0.0) & (t <= 1.0), dist, np.inf)
    return ir_response(dist.min(axis=1)).reshape(8, 2).max(axis=1)


class _PFTrack:
    """One body ir-pf follows: ``particles`` ``(n, 4)`` of world-frame x, y, vx, vy
    (metres, m/s) with equal weight after each update, its ``age`` in ticks and the ticks
    since its readings last supported it."""

    def __init__(self, particles: np.ndarray) -> None:
        self.particles = particles
        self.age = 0
        self.unsupported = 0
        self.expected = np.zeros(8)  # its mean noiseless readings at the last update

    @property
    def mean(self) -> np.ndarray:
        """The particles' mean x, y, vx, vy: where the track is and how it moves."""
        return self.particles.mean(axis=0)

    @property
    def spread(self) -> float:
        """Metres: the root-mean-square distance of its particles from their mean."""
        return float(np.sqrt(self.particles[:, :2].var(axis=0).sum()))


class ParticleTracker:
    """ir-pf: a particle filter per body the IR sensors see, in the world frame.

    Motion model: constant velocity, the velocity turned by ``PF_TURN`` radians and
    changed by ``PF_ACCEL`` m/s per tick (Gaussian), its speed kept below ``PF_SPEED``; a
    particle that stands still stays so (a cylinder, or a robot that stopped, is the
    ``vx = vy = 0`` case). Particles are kept inside the arena (a disc of
    ``obstacle_radius`` touching a wall at most) and outside the robot's body. Likelihood:
    a disc of ``obstacle_radius`` at the particle gives the eight noiseless readings of
    :func:`_disc_readings`; the reading expected at each sensor is the larger of that and
    of what the rest explains there (the known walls, :func:`_wall_readings`, and every
    other track's mean readings); each sensor's reading is scored against it with a
    Gaussian of ``PF_SIGMA`` plus a floor. A particle where no ray reaches (a blind sector
    between the sensors, or beyond range) expects nothing and agrees with empty readings,
    so a body that goes out of sight is kept where it can be. A run of sensors
    (:func:`_runs`) above ``presence_threshold`` whose readings exceed what the tracks and
    walls explain by ``PF_SPAWN`` starts a track, its particles drawn from the fit grid's
    centres by their likelihood, with a random course and a speed up to ``PF_SPEED``
    (``PF_STILL`` of them standing still). A track is dropped after ``PF_FORGET`` ticks
    without support (no sensor above the presence threshold where it expects one), when
    its spread passes ``PF_SPREAD``, or when it comes within ``PF_MERGE`` of an older one.
    """

    def __init__(self, body: float, radius: float, presence: float, dt: float, width: float, height: float,
                 walls: np.ndarray, rng: np.random.Generator, n: int = PF_PARTICLES) -> None:
        self.body, self.radius, self.presence, self.dt = body, radius, presence, dt
        self.width, self.height, self.walls, self.rng, self.n = width, height, walls, rng, n
        self.tracks: list[_PFTrack] = []

    def _readings(self, track: _PFTrack, x: float, y: float, h: float) -> np.ndarray:
        """Each particle's noiseless readings ``(n, 8)`` for the robot at ``(x, y, h)``."""
        dx, dy = track.particles[:, 0] - x, track.particles[:, 1] - y
        c, s = math.cos(h), math.sin(h)
        return _disc_readings(dx * c + dy * s, -dx * s + dy * c, self.body, self.radius)

    def _log_likelihood(self, expected: np.ndarray, ir: np.ndarray) -> np.ndarray:
        """Per row of expected readings ``(n, k)``: the log-likelihood of the ``k`` readings ``ir``."""
        z = (ir[None, :] - expected) / PF_SIGMA
        return np.log(np.exp(-0.5 * z * z) + PF_FLOOR).sum(axis=1)

    def _predict(self, track: _PFTrack, x: float, y: float) -> None:
        """One tick of the motion model, then the arena's and the robot's bounds."""
        p, rng, n = track.particles, self.rng, len(track.particles)
        moving = np.hypot(p[:, 2], p[:, 3]) > 0.0
        turn = rng.normal(0.0, PF_TURN, n)
        c, s = np.cos(turn), np.sin(turn)
        vx, vy = c * p[:, 2] - s * p[:, 3], s * p[:, 2] + c * p[:, 3]
        vx, vy = vx + rng.normal(0.0, PF_ACCEL, n), vy + rng.normal(0.0, PF_ACCEL, n)
        speed = np.hypot(vx, vy)
        cap = np.where(speed > PF_SPEED, PF_SPEED / np.maximum(speed, 1e-12), 1.0)
        p[:, 2], p[:, 3] = np.where(moving, vx * cap, 0.0), np.where(moving, vy * cap, 0.0)
        p[:, 0] += p[:, 2] * self.dt
        p[:, 1] += p[:, 3] * self.dt
        r = self.radius
        for axis, top in ((0, self.width), (1, self.height)):
            low, high = p[:, axis] < r, p[:, axis] > top - r
            p[:, axis] = np.clip(p[:, axis], r, top - r)
            p[low | high, axis + 2] = 0.0  # a body at a wall does not go on into it
        dx, dy = p[:, 0] - x, p[:, 1] - y
        d = np.hypot(dx, dy)
        inside = d < self.body + r
        if inside.any():
            push = (self.body + r) / np.maximum(d[inside], 1e-9)
            p[inside, 0], p[inside, 1] = x + dx[inside] * push, y + dy[inside] * push

    def _resample(self, track: _PFTrack, log_w: np.ndarray) -> None:
        """Systematic resampling by the weights ``exp(log_w)``."""
        w = np.exp(log_w - log_w.max())
        cum = np.cumsum(w / w.sum())
        idx = np.searchsorted(cum, (self.rng.random() + np.arange(self.n)) / self.n)
        track.particles = track.particles[np.minimum(idx, self.n - 1)].copy()

    def _spawn(self, ir: np.ndarray, run_: np.ndarray, explained: np.ndarray, x: float, y: float,
               h: float) -> _PFTrack:
        """A new track for the run's readings: centres drawn from the fit grid by the
        likelihood of the readings of the run and its two neighbours around the ring (as
        :func:`_fitted_centre` scores them; the rest explained by ``explained``),
        jittered by a millimetre; courses at random, speeds uniform up to ``PF_SPEED``."""
        cx, cy, grid = _fit_grid(self.body, self.radius)
        idx = _ring_neighbours(run_)
        log_w = self._log_likelihood(np.maximum(grid[:, idx], explained[None, idx]), ir[idx])
        w = np.exp(log_w - log_w.max())
        j = self.rng.choice(len(cx), self.n, p=w / w.sum())
        lx, ly = cx[j] + self.rng.normal(0.0, 0.001, self.n), cy[j] + self.rng.normal(0.0, 0.001, self.n)
        c, s = math.cos(h), math.sin(h)
        course = self.rng.uniform(-math.pi, math.pi, self.n)
        speed = np.where(self.rng.random(self.n) < PF_STILL, 0.0, self.rng.uniform(0.0, PF_SPEED, self.n))
        return _PFTrack(np.column_stack([x + lx * c - ly * s, y + lx * s + ly * c,
                                         speed * np.cos(course), speed * np.sin(course)]))

    def update(self, ir: np.ndarray, odometry: np.ndarray) -> list[_PFTrack]:
        """One tick: predict every track, weigh it by the readings (the rest of what is
        seen explained by the walls and the other tracks), resample, drop and start
        tracks; returns the tracks."""
        x, y, h = (float(v) for v in odometry)
        walls = _wall_readings(x, y, h, self.body, self.walls)
        for t in self.tracks:
            self._predict(t, x, y)
        expected = [self._readings(t, x, y, h) for t in self.tracks]
        means = [e.mean(axis=0) for e in expected]
        for k, t in enumerate(self.tracks):
            rest = np.max([walls] + [m for j, m in enumerate(means) if j != k], axis=0)
            log_w = self._log_likelihood(np.maximum(expected[k], rest[None, :]), ir)
            self._resample(t, log_w)
            t.particles[:, :2] += self.rng.normal(0.0, PF_JITTER, (self.n, 2))
            t.expected = self._readings(t, x, y, h).mean(axis=0)
            t.age += 1
            supported = bool(((ir > self.presence) & (t.expected > 0.5 * self.presence)).any())
            t.unsupported = 0 if supported else t.unsupported + 1
        explained = np.max([walls] + [t.expected for t in self.tracks], axis=0)
        for run_ in _runs(ir > self.presence):
            if (ir[run_] - explained[run_]).max() > PF_SPAWN:
                new = self._spawn(ir, run_, explained, x, y, h)
                new.expected = self._readings(new, x, y, h).mean(axis=0)
                explained = np.maximum(explained, new.expected)
                self.tracks.append(new)
        kept: list[_PFTrack] = []
        for t in sorted(self.tracks, key=lambda t: -t.age):
            if t.unsupported > PF_FORGET or t.spread > PF_SPREAD:
                continue
            if any(math.dist(t.mean[:2], k.mean[:2]) < PF_MERGE for k in kept):
                continue
            kept.append(t)
        self.tracks = kept
        return kept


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


def predict(x: float, y: float, h: float, left: float, right: float, axle: float, steps: int,
            dt: float) -> list[tuple[float, float]]:
    """The robot's centre over ``steps`` ticks under constant wheel speeds."""
    v, w = 0.5 * (left + right), (right - left) / axle
    out = []
    for _ in range(steps):
        h += w * dt
        x += v * math.cos(h) * dt
        y += v * math.sin(h) * dt
        out.append((x, y))
    return out


def min_gap(path: list[tuple[float, float]], others: list[tuple[float, float, float, float]], dt: float,
            contact: float) -> float:
    """Smallest predicted gap (metres, negative: contact) to bodies at ``(x, y, vx, vy)``."""
    gap = math.inf
    for k, (px, py) in enumerate(path, start=1):
        for ox, oy, vx, vy in others:
            gap = min(gap, math.hypot(px - ox - vx * k * dt, py - oy - vy * k * dt) - contact)
    return gap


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
        for run_ in _runs(ir > p.presence_threshold):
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
        others = []
        for t in self.pf.update(ir, readings["odometry"]):
            mx, my, vx, vy = (float(v) for v in t.mean)
            bearing = abs(math.remainder(math.atan2(my - y, mx - x) - h, 2 * math.pi))
            if t.age >= 3 and math.hypot(vx, vy) * self.dt > p.moving_step and bearing > self.flank:
                others.append((mx, my, vx, vy))
        if not others:
            return None
        return self._escape(command, x, y, h, ir, others)

    def _escape(self, command: Any, x: float, y: float, h: float, ir: np.ndarray,
                others: list[tuple[float, float, float, float]]) -> tuple[float, float] | None:
        def gap(left: float, right: float) -> float:
            return min_gap(predict(x, y, h, left, right, self.axle, self.steps, self.dt), others, self.dt,
                           self.contact)

        now = gap(command.left, command.right)
        if now >= self.margin:
            return None
        front_clear, rear_clear = ir[self.front].max() < self.near, ir[[6, 7]].max() < self.near
        open_ = [c for c in self.candidates
                 if (c[0] + c[1] > 0 and front_clear) or (c[0] + c[1] < 0 and rear_clear) or c[0] + c[1] == 0]
        if not open_:
            return None
        gaps = [gap(*cand) for cand in open_]
        k = max(range(len(open_)), key=gaps.__getitem__)  # the first of equals, as max() keeps
        return open_[k] if gaps[k] > now else None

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
    p.add_argument("--arm", default="motion")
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
