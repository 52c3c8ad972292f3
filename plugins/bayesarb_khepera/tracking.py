"""Tracking the bodies the IR sensors see: a particle filter per body, and the
prediction of the robot's path against them.

The IR sensors give a body's range along a few rays and nothing between them; one
reading does not say where along a sensor's ±7.5° rays a body is, nor which way it
moves. :class:`ParticleTracker` keeps, for each body seen, a particle filter over its
position and velocity in the world (placed with the ``odometry`` sensor): a
constant-velocity motion model, and each particle weighed by how well a disc there
explains the eight readings (:func:`disc_readings`, the same ray cast and IR curve as the
world's sensors), the known walls and the other tracks explaining the rest. A particle
in a blind sector between the sensors expects no reading, so a body that leaves the
sensors' view is carried on where it can be. It is sequential Bayesian estimation (a
bootstrap filter), approximate by sampling; its random numbers come from the generator
it is given.

:func:`predict` and :func:`min_gap` predict the robot's path under a wheel command and
its gap to bodies moving at constant velocity; :func:`escape` picks, among candidate
commands, the one that keeps the largest predicted gap; :func:`moving_tracks` picks the
tracks worth predicting. The ``khepera-evade`` perception uses them for ``contact_predicted`` and the ``evade`` behavior's command
(``docs/robot-kit.md``); ``benchmarks/escape_lookahead.py`` uses them for its shields.
"""

from __future__ import annotations

import math
from collections.abc import Sequence

import numpy as np

from .sensors import SENSOR_AXES, ir_response

__all__ = ["RING", "ring_runs", "ring_neighbours", "ray_discs", "disc_readings", "fit_grid", "wall_readings",
           "predict", "min_gap", "escape", "moving_tracks", "Track", "ParticleTracker"]

#: the IR sensors in angular order around the ring (left, front, right, rear)
RING = (0, 1, 2, 3, 4, 5, 7, 6)

#: each sensor's two rays (sensor by sensor, at ±7.5° off its axis: the IR sensors'
#: default two rays in ±15°): their angles from the heading
_RAY_AXIS = np.repeat(SENSOR_AXES, 2)
_RAY_ANGLES = _RAY_AXIS + np.tile(np.radians([-7.5, 7.5]), 8)


def ray_discs(px: np.ndarray, py: np.ndarray, c: np.ndarray, s: np.ndarray, cx: np.ndarray, cy: np.ndarray,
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


def disc_readings(cx: np.ndarray, cy: np.ndarray, body: float, radius: float) -> np.ndarray:
    """The eight noiseless readings ``(n, 8)`` a disc of ``radius`` centred at each
    robot-frame ``(cx, cy)`` gives: each sensor's two rays from the rim (``body``), the
    nearer hit through the IR curve."""
    d = ray_discs(body * np.cos(_RAY_AXIS), body * np.sin(_RAY_AXIS), np.cos(_RAY_ANGLES),
                  np.sin(_RAY_ANGLES), np.asarray(cx)[:, None], np.asarray(cy)[:, None], radius)
    return ir_response(d).reshape(len(d), 8, 2).max(axis=2)


_FIT_GRIDS: dict[tuple[float, float], tuple[np.ndarray, np.ndarray, np.ndarray]] = {}


def fit_grid(body: float, radius: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Candidate centres (robot frame: every 3° around, 0-50 mm of gap in 2 mm steps) and
    the eight noiseless readings a disc of ``radius`` there gives (:func:`disc_readings`)."""
    key = (body, radius)
    if key not in _FIT_GRIDS:
        bearing, reach = np.meshgrid(np.radians(np.arange(-180.0, 180.0, 3.0)),
                                     body + radius + np.arange(0.0, 0.052, 0.002), indexing="ij")
        cx, cy = (reach * np.cos(bearing)).ravel(), (reach * np.sin(bearing)).ravel()
        _FIT_GRIDS[key] = (cx, cy, disc_readings(cx, cy, body, radius))
    return _FIT_GRIDS[key]


def ring_neighbours(run_: np.ndarray) -> list[int]:
    """The run's sensors and their two neighbours around the ring, in index order."""
    ks = [RING.index(int(i)) for i in run_]
    return sorted({RING[(k + d) % 8] for k in ks for d in (-1, 0, 1)})


def ring_runs(seen: np.ndarray) -> list[np.ndarray]:
    """Sensor indices of each run of neighbours (around the ring) that see something."""
    order = list(RING)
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


def escape(command: tuple[float, float], x: float, y: float, h: float, others: Sequence[tuple[float, float, float, float]],
           candidates: Sequence[tuple[float, float]], *, axle: float, steps: int, dt: float, contact: float,
           margin: float, front_clear: bool, rear_clear: bool) -> tuple[float, float] | None:
    """The candidate wheel command that keeps the largest predicted gap to ``others``
    (bodies at ``(x, y, vx, vy)``, m/s) over ``steps`` ticks, when ``command`` comes within
    ``margin`` metres of one; ``None`` when it does not, or when no open candidate does
    better. A candidate that drives ahead needs ``front_clear``, one that drives back
    ``rear_clear``; a spin or a stop is always open. The first of equal candidates wins."""
    def gap(left: float, right: float) -> float:
        return min_gap(predict(x, y, h, left, right, axle, steps, dt), list(others), dt, contact)

    now = gap(*command)
    if now >= margin:
        return None
    open_ = [c for c in candidates
             if (c[0] + c[1] > 0 and front_clear) or (c[0] + c[1] < 0 and rear_clear) or c[0] + c[1] == 0]
    if not open_:
        return None
    gaps = [gap(*cand) for cand in open_]
    k = max(range(len(open_)), key=gaps.__getitem__)
    return open_[k] if gaps[k] > now else None


def moving_tracks(tracks: Sequence["Track"], x: float, y: float, h: float, dt: float, moving_step: float,
                  flank: float) -> list[tuple[float, float, float, float]]:
    """Each track three ticks old or more that moves faster than ``moving_step`` metres per
    tick and lies more than ``flank`` radians off the heading of a robot at ``(x, y, h)``,
    as its particles' mean ``(x, y, vx, vy)``: the bodies :func:`escape` predicts."""
    out = []
    for t in tracks:
        mx, my, vx, vy = (float(v) for v in t.mean)
        bearing = abs(math.remainder(math.atan2(my - y, mx - x) - h, 2 * math.pi))
        if t.age >= 3 and math.hypot(vx, vy) * dt > moving_step and bearing > flank:
            out.append((mx, my, vx, vy))
    return out


#: the particle filter: particles per track; the readings' noise (a Gaussian's standard
#: deviation, a soft stand-in for the sensors' uniform ±5 % of full scale) and the likelihood's floor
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


def wall_readings(x: float, y: float, h: float, body: float, segments: np.ndarray) -> np.ndarray:
    """The eight noiseless readings the known walls (``segments``: ``(S, 4)`` rows of
    ax, ay, bx, by in the world) give a robot at ``(x, y, h)``: each sensor's two rays
    from the rim, the nearer hit through the IR curve (as the world casts them)."""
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


class Track:
    """One body the filter follows: ``particles`` ``(n, 4)`` of world-frame x, y, vx, vy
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
    """A particle filter per body the IR sensors see, in the world frame.

    Motion model: constant velocity, the velocity turned by ``PF_TURN`` radians and
    changed by ``PF_ACCEL`` m/s per tick (Gaussian), its speed kept below ``PF_SPEED``; a
    particle that stands still stays so (a cylinder, or a robot that stopped, is the
    ``vx = vy = 0`` case). Particles are kept inside the arena (a disc of
    ``obstacle_radius`` touching a wall at most) and outside the robot's body. Likelihood:
    a disc of ``obstacle_radius`` at the particle gives the eight noiseless readings of
    :func:`disc_readings`; the reading expected at each sensor is the larger of that and
    of what the rest explains there (the known walls, :func:`wall_readings`, and every
    other track's mean readings); each sensor's reading is scored against it with a
    Gaussian of ``PF_SIGMA`` plus a floor. A particle where no ray reaches (a blind sector
    between the sensors, or beyond range) expects nothing and agrees with empty readings,
    so a body that goes out of sight is kept where it can be. A run of sensors
    (:func:`ring_runs`) above ``presence_threshold`` whose readings exceed what the tracks and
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
        self.tracks: list[Track] = []

    def _readings(self, track: Track, x: float, y: float, h: float) -> np.ndarray:
        """Each particle's noiseless readings ``(n, 8)`` for the robot at ``(x, y, h)``."""
        dx, dy = track.particles[:, 0] - x, track.particles[:, 1] - y
        c, s = math.cos(h), math.sin(h)
        return disc_readings(dx * c + dy * s, -dx * s + dy * c, self.body, self.radius)

    def _log_likelihood(self, expected: np.ndarray, ir: np.ndarray) -> np.ndarray:
        """Per row of expected readings ``(n, k)``: the log-likelihood of the ``k`` readings ``ir``."""
        z = (ir[None, :] - expected) / PF_SIGMA
        return np.log(np.exp(-0.5 * z * z) + PF_FLOOR).sum(axis=1)

    def _predict(self, track: Track, x: float, y: float) -> None:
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

    def _resample(self, track: Track, log_w: np.ndarray) -> None:
        """Systematic resampling by the weights ``exp(log_w)``."""
        w = np.exp(log_w - log_w.max())
        cum = np.cumsum(w / w.sum())
        idx = np.searchsorted(cum, (self.rng.random() + np.arange(self.n)) / self.n)
        track.particles = track.particles[np.minimum(idx, self.n - 1)].copy()

    def _spawn(self, ir: np.ndarray, run_: np.ndarray, explained: np.ndarray, x: float, y: float,
               h: float) -> Track:
        """A new track for the run's readings: centres drawn from the fit grid by the
        likelihood of the readings of the run and its two neighbours around the ring (as
        the benchmark's ir-fit source scores them; the rest explained by ``explained``),
        jittered by a millimetre; courses at random, speeds uniform up to ``PF_SPEED``."""
        cx, cy, grid = fit_grid(self.body, self.radius)
        idx = ring_neighbours(run_)
        log_w = self._log_likelihood(np.maximum(grid[:, idx], explained[None, idx]), ir[idx])
        w = np.exp(log_w - log_w.max())
        j = self.rng.choice(len(cx), self.n, p=w / w.sum())
        lx, ly = cx[j] + self.rng.normal(0.0, 0.001, self.n), cy[j] + self.rng.normal(0.0, 0.001, self.n)
        c, s = math.cos(h), math.sin(h)
        course = self.rng.uniform(-math.pi, math.pi, self.n)
        speed = np.where(self.rng.random(self.n) < PF_STILL, 0.0, self.rng.uniform(0.0, PF_SPEED, self.n))
        return Track(np.column_stack([x + lx * c - ly * s, y + lx * s + ly * c,
                                      speed * np.cos(course), speed * np.sin(course)]))

    def update(self, ir: np.ndarray, odometry: np.ndarray) -> list[Track]:
        """One tick: predict every track, weigh it by the readings (the rest of what is
        seen explained by the walls and the other tracks), resample, drop and start
        tracks; returns the tracks."""
        x, y, h = (float(v) for v in odometry)
        walls = wall_readings(x, y, h, self.body, self.walls)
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
        for run_ in ring_runs(ir > self.presence):
            if (ir[run_] - explained[run_]).max() > PF_SPAWN:
                new = self._spawn(ir, run_, explained, x, y, h)
                new.expected = self._readings(new, x, y, h).mean(axis=0)
                explained = np.maximum(explained, new.expected)
                self.tracks.append(new)
        kept: list[Track] = []
        for t in sorted(self.tracks, key=lambda t: -t.age):
            if t.unsupported > PF_FORGET or t.spread > PF_SPREAD:
                continue
            if any(math.dist(t.mean[:2], k.mean[:2]) < PF_MERGE for k in kept):
                continue
            kept.append(t)
        self.tracks = kept
        return kept
