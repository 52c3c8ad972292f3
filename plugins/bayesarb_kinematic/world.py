"""The kinematic world: a 2D walled pen with discs, differential drive and a goal light.

Bodies
    The pen's four walls (segments from ``(0, 0)`` to ``(width, height)``, named
    ``wall:south``, ``wall:east``, ``wall:north``, ``wall:west``), the scenario's inner
    walls (``wall:inner<i>``), static cylinders (the layout's names, ``cylinder<i>``), the
    controlled robot (``robot``) and the moving obstacle robots (their scenario names).
    Every robot is a disc with a differential drive.

Motion
    Wheel speeds are clipped to ``robot.max_speed`` (obstacles: to the larger of their
    speed and the robot's top speed) and integrated on the exact arc. A control step is
    cut into a few sub-steps so that the arc never leaves its chord by more than
    :data:`SAGITTA_TOLERANCE`; on each sub-step the discs move along the chord, inflated
    by that sagitta, and the exact time of first contact against every segment and disc
    is solved in closed form. So no contact is missed at any speed, and a body that hits
    something is stopped at the contact, never inside it.

Collisions
    The controlled robot hitting anything, or being hit by a moving obstacle, gives an
    event ``Event("collision", body="robot", other=...)`` (``Observation.done`` from then on);
    the control loop's rules (:mod:`bayesarb.episode`) end the episode. A moving obstacle hitting a wall, a cylinder or another
    obstacle is not a failure: it is reported with ``body=<obstacle name>``, the obstacle
    stops at the contact and its motion is told (``notify_collision(other)`` when the
    motion is a :class:`~bayesarb.interfaces.CollisionAwareMotion`) so that it turns away.

Rays
    :meth:`KinematicWorld.ray_distances` first keeps the walls and discs whose bounding
    boxes meet the box all the rays reach into (with short sensor rays usually none,
    one or two), then solves each ray against those of them whose boxes meet its own, in
    closed form. :meth:`KinematicWorld.static_ray_distances` leaves every robot out
    (:class:`~bayesarb.interfaces.RobotBlindRays`). The moving obstacles' rays
    (:class:`~bayesarb.interfaces.RaySensingMotion`) are cast in one query per step
    (:func:`bayesarb_kinematic.arena.obstacle_commands`).

Numbers
    A scenario has a handful of bodies: the per-step work (the free arcs, the broad
    phase, the rays, the light) runs on Python floats, body by body, where numpy's fixed
    cost per call would be most of the time; the contact solver, run only when the
    broad phase finds something within reach, is vectorized over every body and
    obstacle (:mod:`bayesarb_kinematic.geometry`).

Light
    :meth:`KinematicWorld.light_intensity` is the goal light of
    :func:`bayesarb_kinematic.arena.light_intensity`, without occlusion.
"""

from __future__ import annotations

import math
from typing import Any
from collections.abc import Sequence

import numpy as np

from bayesarb.errors import UnknownNameError
from bayesarb.interfaces import Event, MotorCommand, Observation, Pose, World
from bayesarb.scenario import Layout, Scenario, sample_layout

from . import arena
from . import geometry as geo

__all__ = ["KinematicWorld", "SAGITTA_TOLERANCE", "WALL_NAMES"]

SAGITTA_TOLERANCE = 5e-5
"""Largest distance (m) between an arc and the chord a sub-step moves a body along."""

WALL_NAMES = ("wall:south", "wall:east", "wall:north", "wall:west")
_BACKOFF = 1e-8  # m: a stopped body is left this far outside what it touched
#: sub-steps of one control step at most; the sagitta rule asks for more only at turn
#: rates no wheel limit allows
_MAX_SUBSTEPS = 64
#: m: added to every body's reach in the broad phase, far above the rounding of the
#: distances it is compared with, so that a contact at the reach's very end is kept
_REACH_MARGIN = 1e-9
#: m: a (ray, body) pair is skipped when their bounding boxes are further apart than this
_BOX_MARGIN = 1e-9
#: contacts whose time of impact lies within this (a fraction of the chord) of the first
#: one happen at the same instant: each is reported
_SAME_CONTACT = 1e-12


class KinematicWorld(World):
    """A 2D world for the scenario's arena; see the module docstring for the model.

    Besides the :class:`~bayesarb.interfaces.World` interface it exposes ``layout`` (the
    episode's :class:`~bayesarb.scenario.Layout`), ``obstacle_poses``, ``time``,
    ``robot_radius``, ``body_names``, ``segment_names`` and ``cylinder_names``, and the
    capabilities :class:`~bayesarb.interfaces.RobotBody`,
    :class:`~bayesarb.interfaces.RobotBlindRays`, :class:`~bayesarb.interfaces.ConeSensing` and :class:`~bayesarb.interfaces.LightField`.
    """

    name = "kinematic"

    def __init__(self, scenario: Scenario, host: Any = None) -> None:
        self.scenario = scenario
        self.dt = float(scenario.control_step)
        self.robot_radius = scenario.robot.diameter / 2.0
        self.wheel_distance = float(scenario.robot.wheel_distance)
        self.max_speed = float(scenario.robot.max_speed)
        w, h = scenario.arena.width, scenario.arena.height
        segments = [((0.0, 0.0), (w, 0.0)), ((w, 0.0), (w, h)), ((w, h), (0.0, h)), ((0.0, h), (0.0, 0.0))]
        segments += [tuple(map(tuple, s)) for s in scenario.arena.walls]  # type: ignore[misc]
        self.segment_names: list[str] = list(WALL_NAMES) + [f"wall:inner{i}" for i in range(len(scenario.arena.walls))]
        self._seg_a = np.array([s[0] for s in segments], dtype=float)
        self._seg_b = np.array([s[1] for s in segments], dtype=float)
        lo, hi = np.minimum(self._seg_a, self._seg_b), np.maximum(self._seg_a, self._seg_b)
        #: per segment (x min, x max, y min, y max): what the broad phases test first
        self._seg_boxes = [(a[0], b[0], a[1], b[1]) for a, b in zip(lo.tolist(), hi.tolist())]
        #: per segment, for the rays: its start (ax, ay), direction (ex, ey) and box
        self._seg_rays = [(ax, ay, bx - ax, by - ay, *box) for (ax, ay), (bx, by), box
                          in zip(self._seg_a.tolist(), self._seg_b.tolist(), self._seg_boxes)]
        self._motion_items = arena.resolve_motions(scenario, host)
        self.layout: Layout | None = None
        self.time = 0.0
        self._steps = 0
        self.reset(scenario.seed)

    # -- episode ---------------------------------------------------------------------
    def reset(self, seed: int) -> Observation:
        s = self.scenario
        layout = sample_layout(s, int(seed))
        self.layout = layout
        self.cylinder_names = [c.name for c in layout.cylinders]
        self._cyl_c = np.array([[c.x, c.y] for c in layout.cylinders], dtype=float).reshape(-1, 2)
        self._cyl_r = np.array([c.radius for c in layout.cylinders], dtype=float)
        #: per cylinder (x, y, radius) and, for the rays, with its box
        self._cylinders = [(c.x, c.y, c.radius) for c in layout.cylinders]
        self._cyl_rays = [(x, y, r, x - r, x + r, y - r, y + r) for x, y, r in self._cylinders]
        self.body_names = ["robot", *(m.name for m in layout.moving)]
        self._pos = np.array([layout.robot[:2], *[(m.x, m.y) for m in layout.moving]], dtype=float)
        self._heading = np.array([layout.robot[2], *[m.heading for m in layout.moving]], dtype=float)
        self._radii = [self.robot_radius, *(m.diameter / 2.0 for m in layout.moving)]
        self._radius = np.array(self._radii, dtype=float)
        self._caps = [self.max_speed, *(max(m.speed, self.max_speed) for m in layout.moving)]
        self._motions = arena.build_motions(s, self._motion_items, layout, int(seed), self.wheel_distance, self.dt)
        self._ray_sensing = arena.ray_sensing(self._motions)
        self._steps = 0
        self.time = 0.0
        self._done = False
        return self._observation()

    def step(self, command: MotorCommand) -> tuple[Observation, list[Event]]:
        poses = self._poses()
        commands = [command, *arena.obstacle_commands(self, self._motions, self._ray_sensing, poses[1:],
                                                      self._radii[1:], self.time, self._blind_cast)]
        wheels = [(arena.clip_wheel(c.left, cap), arena.clip_wheel(c.right, cap))
                  for c, cap in zip(commands, self._caps)]
        contacts = self._advance(wheels, poses, *self._within_reach(wheels, poses))
        self._steps += 1
        self.time = self._steps * self.dt
        events: list[Event] = []
        for body, other in contacts:
            i = self.body_names.index(body)
            detail = {"x": float(self._pos[i, 0]), "y": float(self._pos[i, 1])}
            events.append(Event("collision", self.time, body=body, other=other, detail=detail))
            # tell each obstacle involved: the one that hit, and the one it hit (which may
            # have run into the controlled robot)
            if body != "robot":
                arena.notify_bump(self._motions[i - 1], other)
            if other.startswith("robot:"):
                arena.notify_bump(self._motions[self.body_names.index(other[6:]) - 1], "robot:" + body)
        if not self._done and any(e.body == "robot" for e in events):
            self._done = True  # the robot touched something (the control loop's rules end the episode)
        return self._observation(), events

    # -- integration -----------------------------------------------------------------
    def _within_reach(self, wheels: list[tuple[float, float]], poses: list[Pose]) -> tuple[bool, bool, bool]:
        """Broad phase: which kinds of contact (segments, cylinders, pairs of bodies) are
        possible within this step.

        A body on an arc stays within its arc length ``|v| dt`` of where it starts, so a
        contact whose clearance exceeds the reach of the bodies involved is impossible.
        Segments are tested by bounding box (exact for the axis-aligned pen walls,
        conservative for a slanted inner wall).
        """
        half_dt = self.dt / 2.0
        hypot = math.hypot
        seg = cyl = False
        grown = []  # how far each body may extend from its centre within the step
        for (left, right), radius, pose in zip(wheels, self._radii, poses):
            g = radius + abs(left + right) * half_dt + _REACH_MARGIN
            grown.append(g)
            x, y = pose.x, pose.y
            lx, hx, ly, hy = x - g, x + g, y - g, y + g
            seg = seg or any(x0 <= hx and x1 >= lx and y0 <= hy and y1 >= ly for x0, x1, y0, y1 in self._seg_boxes)
            cyl = cyl or any(hypot(x - cx, y - cy) - cr <= g for cx, cy, cr in self._cylinders)
        pair = any(hypot(poses[i].x - poses[j].x, poses[i].y - poses[j].y) <= grown[i] + grown[j]
                   for i in range(len(poses)) for j in range(i + 1, len(poses)))
        return seg, cyl, pair

    def _advance(self, wheels: list[tuple[float, float]], poses: list[Pose], seg: bool, cyl: bool,
                 pair: bool) -> list[tuple[str, str]]:
        """Move every body one control step; return the contacts as (body, other).

        ``seg``, ``cyl``, ``pair`` say which kinds of contact are possible (see
        :meth:`_within_reach`). With none, every body drives its exact arc in one go;
        otherwise the step is cut into sub-steps whose chords, inflated by their
        sagitta, are swept against what may be hit.
        """
        dt = self.dt
        speeds = [(left + right) / 2.0 for left, right in wheels]
        turns = [(right - left) / self.wheel_distance for left, right in wheels]
        if not (seg or cyl or pair):
            ends = [geo.arc_pose(p.x, p.y, p.heading, v, w, dt) for p, v, w in zip(poses, speeds, turns)]
            self._pos = np.array([(x, y) for x, y, _ in ends])
            self._heading = np.array([geo.wrap(h) for _, _, h in ends])
            return []
        v, omega = np.array(speeds), np.array(turns)
        # sagitta of one sub-step's arc: R (1 - cos(dtheta / 2)) <= |v omega| (dt / n)^2 / 8
        bend = float(np.max(np.abs(v * omega))) * dt * dt / 8.0
        n = 1 if bend <= SAGITTA_TOLERANCE else min(_MAX_SUBSTEPS, math.ceil(math.sqrt(bend / SAGITTA_TOLERANCE)))
        nb = len(v)
        progress = np.zeros(nb)           # fraction of the control step each body has driven
        stopped = np.zeros(nb, dtype=bool)
        contacts: list[tuple[str, str]] = []
        seen: set[tuple[str, str]] = set()
        for j in range(n):
            s1 = (j + 1) / n
            ends = [geo.arc_pose(p.x, p.y, p.heading, vb, wb, s1 * dt) for p, vb, wb in zip(poses, speeds, turns)]
            disp = np.array([(x, y) for x, y, _ in ends]) - self._pos
            disp[stopped] = 0.0
            half = np.abs(omega) * dt / n / 2.0
            with np.errstate(divide="ignore", invalid="ignore"):
                sag = np.where(np.abs(omega) > 1e-12, np.abs(v / omega) * (1.0 - np.cos(half)), 0.0)
            sag[stopped] = 0.0
            radius = self._radius + sag
            for _ in range(nb + 1):
                moving = ~stopped & ((disp * disp).sum(axis=1) > 0.0)
                if not moving.any():
                    break
                t_seg = (geo.toi_segments(self._pos, disp, radius, self._seg_a, self._seg_b) if seg
                         else np.full((nb, 0), np.inf))
                t_cyl = geo.toi_discs(self._pos, disp, radius, self._cyl_c, self._cyl_r) if cyl else np.full((nb, 0), np.inf)
                t_pair = geo.toi_pairs(self._pos, disp, radius) if pair and nb > 1 else np.full((nb, nb), np.inf)
                t_seg[~moving] = np.inf
                t_cyl[~moving] = np.inf
                both_still = ~moving[:, None] & ~moving[None, :]
                t_pair[both_still] = np.inf
                t_min = min(t_seg.min(initial=np.inf), t_cyl.min(initial=np.inf), t_pair.min(initial=np.inf))
                if not t_min <= 1.0:
                    self._pos += disp
                    progress[moving] = s1
                    break
                # back off a hair so the stopped body stays strictly outside
                speed = np.sqrt((disp * disp).sum(axis=1))
                frac = np.where(speed > 0, np.maximum(0.0, t_min - _BACKOFF / np.maximum(speed, 1e-300)), 0.0)
                self._pos += disp * frac[:, None]
                progress[moving] += (s1 - progress[moving]) * frac[moving]
                hit_now = np.zeros(nb, dtype=bool)
                tol = t_min + _SAME_CONTACT
                for b in np.nonzero(moving)[0]:
                    for i in np.nonzero(t_seg[b] <= tol)[0]:
                        self._add(contacts, seen, self.body_names[b], self.segment_names[i])
                        hit_now[b] = True
                    for i in np.nonzero(t_cyl[b] <= tol)[0]:
                        self._add(contacts, seen, self.body_names[b], self.cylinder_names[i])
                        hit_now[b] = True
                for b, c in zip(*np.nonzero(np.triu(t_pair <= tol, 1))):
                    hit_now[b] = hit_now[c] = True
                    first, second = self.body_names[b], self.body_names[c]
                    if first == "robot":
                        self._add(contacts, seen, "robot", f"robot:{second}")
                    elif second == "robot":
                        self._add(contacts, seen, "robot", f"robot:{first}")
                    else:
                        self._add(contacts, seen, first, f"robot:{second}")
                        self._add(contacts, seen, second, f"robot:{first}")
                stopped |= hit_now
                disp = disp * (1.0 - frac[:, None])
                disp[stopped] = 0.0
        # headings follow each body's progress along its own arc
        self._heading = np.array([geo.wrap(p.heading + w * dt * (done if stop else 1.0))
                                  for p, w, done, stop in zip(poses, turns, progress.tolist(), stopped.tolist())])
        return contacts

    @staticmethod
    def _add(contacts: list[tuple[str, str]], seen: set[tuple[str, str]], body: str, other: str) -> None:
        if (body, other) not in seen:
            seen.add((body, other))
            contacts.append((body, other))

    # -- sensing -----------------------------------------------------------------------
    def ray_distances(self, origins: np.ndarray, angles: np.ndarray, max_range: float, exclude: str = "robot",
                      include_robots: bool = True) -> np.ndarray:
        """Distance along each ray to the first wall, cylinder or robot; ``inf`` past ``max_range``.

        ``exclude`` names the body carrying the sensor (``"robot"`` or an obstacle's name);
        ``include_robots=False`` makes the rays ignore every robot (the controlled one and
        the moving obstacles), as for a wanderer that senses only walls and cylinders.
        An origin inside a disc gives distance 0. One origin may serve every angle.
        """
        o = np.asarray(origins, dtype=float).reshape(-1, 2)
        ang = np.asarray(angles, dtype=float).reshape(-1).tolist()
        if len(o) != len(ang):
            if len(o) != 1:
                raise ValueError(f"ray_distances: {len(o)} origins for {len(ang)} angles")
            o = np.broadcast_to(o, (len(ang), 2))
        if include_robots and exclude and exclude not in self.body_names:
            raise UnknownNameError("body", exclude, self.body_names)
        if not ang:
            return np.zeros(0)
        cos, sin = math.cos, math.sin
        found = self._cast(o[:, 0].tolist(), o[:, 1].tolist(), [cos(a) for a in ang], [sin(a) for a in ang],
                           [float(max_range)] * len(ang), exclude if include_robots else None)
        return np.array(found)

    def static_ray_distances(self, origins: np.ndarray, angles: np.ndarray, max_range: float) -> np.ndarray:
        """:meth:`ray_distances` against walls and cylinders only (no robot)."""
        return self.ray_distances(origins, angles, max_range, exclude="", include_robots=False)

    def cone_distances(self, origins: np.ndarray, angles: np.ndarray, half_angle: float, max_range: float,
                       exclude: str = "robot") -> np.ndarray:
        """Per cone (apex ``origins[i]``, axis ``angles[i]``, ``±half_angle`` radians): the
        distance to the nearest point of a wall, cylinder or robot (but ``exclude``) inside
        it, ``inf`` past ``max_range`` (:func:`~bayesarb_kinematic.geometry.cone_distance`;
        :class:`~bayesarb.interfaces.ConeSensing`)."""
        o = np.asarray(origins, dtype=float).reshape(-1, 2).tolist()
        ang = np.asarray(angles, dtype=float).reshape(-1).tolist()
        if exclude and exclude not in self.body_names:
            raise UnknownNameError("body", exclude, self.body_names)
        if not ang:
            return np.zeros(0)
        reach = float(max_range)
        lx, ly = min(x for x, _ in o) - reach, min(y for _, y in o) - reach
        hx, hy = max(x for x, _ in o) + reach, max(y for _, y in o) + reach
        segs = [(ax, ay, ax + ex, ay + ey) for ax, ay, ex, ey, x0, x1, y0, y1 in self._seg_rays
                if x0 <= hx and x1 >= lx and y0 <= hy and y1 >= ly]
        discs = [(x, y, r) for x, y, r, x0, x1, y0, y1 in self._cyl_rays if x0 <= hx and x1 >= lx and y0 <= hy and y1 >= ly]
        discs += [(x, y, r) for name, (x, y), r in zip(self.body_names, self._pos.tolist(), self._radii)
                  if name != exclude and x - r <= hx and x + r >= lx and y - r <= hy and y + r >= ly]
        out = [geo.cone_distance(x, y, a, float(half_angle), segs, discs) for (x, y), a in zip(o, ang)]
        return np.array([d if d <= reach else math.inf for d in out])

    def _blind_cast(self, xs: list[float], ys: list[float], cosines: list[float], sines: list[float],
                    ranges: list[float]) -> list[float]:
        """:meth:`_cast` with every robot left out (the obstacles' own rays)."""
        return self._cast(xs, ys, cosines, sines, ranges, None)

    def _cast(self, xs: Sequence[float], ys: Sequence[float], cosines: Sequence[float], sines: Sequence[float],
              ranges: Sequence[float], exclude: str | None) -> list[float]:
        """Rays from ``(xs, ys)`` along ``(cosines, sines)``, each reaching its ``ranges``
        entry, against walls, cylinders and, unless ``exclude`` is ``None``, every robot but
        the one it names: the distance to the first hit, ``inf`` for none within range.

        Broad phase: the bodies whose bounding boxes meet the box every ray's reach lies
        in; then each ray against those whose boxes meet its own (grown by
        :data:`_BOX_MARGIN`, far above rounding). Any hit within range lies in both
        boxes, so what is skipped could only have been out of range.
        """
        inf = math.inf
        longest = max(ranges)
        lx, ly = min(xs) - longest, min(ys) - longest
        hx, hy = max(xs) + longest, max(ys) + longest
        segs = [t for t in self._seg_rays if t[4] <= hx and t[5] >= lx and t[6] <= hy and t[7] >= ly]
        discs = [t for t in self._cyl_rays if t[3] <= hx and t[4] >= lx and t[5] <= hy and t[6] >= ly]
        if exclude is not None:
            for name, (x, y), r in zip(self.body_names, self._pos.tolist(), self._radii):
                if name != exclude and x - r <= hx and x + r >= lx and y - r <= hy and y + r >= ly:
                    discs.append((x, y, r, x - r, x + r, y - r, y + r))
        if not segs and not discs:
            return [inf] * len(xs)
        sqrt = math.sqrt
        m = _BOX_MARGIN
        out = []
        for ox, oy, c, sn, reach in zip(xs, ys, cosines, sines, ranges):
            px, py = ox + reach * c, oy + reach * sn
            lx, hx = (ox - m, px + m) if ox <= px else (px - m, ox + m)
            ly, hy = (oy - m, py + m) if oy <= py else (py - m, oy + m)
            best = inf
            for ax, ay, ex, ey, x0, x1, y0, y1 in segs:
                if x0 > hx or x1 < lx or y0 > hy or y1 < ly:
                    continue
                # o + dist u = a + t e, for t in [0, 1]
                denom = c * ey - sn * ex
                if denom == 0.0:  # parallel to the segment
                    continue
                wx, wy = ax - ox, ay - oy
                dist = (wx * ey - wy * ex) / denom
                t = (wx * sn - wy * c) / denom
                if 0.0 <= dist < best and 0.0 <= t <= 1.0:
                    best = dist
            for dx, dy, rad, x0, x1, y0, y1 in discs:
                if x0 > hx or x1 < lx or y0 > hy or y1 < ly:
                    continue
                # |o + dist u - centre| = rad: dist^2 + 2 b dist + cc = 0
                qx, qy = ox - dx, oy - dy
                b = qx * c + qy * sn
                cc = qx * qx + qy * qy - rad * rad
                if cc <= 0.0:  # the origin is inside the disc
                    best = 0.0
                    continue
                disc = b * b - cc
                if disc < 0.0:
                    continue
                hit = -b - sqrt(disc)
                if 0.0 <= hit < best:
                    best = hit
            out.append(best if best <= reach else inf)
        return out

    def light_intensity(self, points: np.ndarray, angles: np.ndarray) -> np.ndarray:
        """Light in ``[0, 1]`` from the goal light at ``points (n, 2)`` for sensors facing
        ``angles``: :func:`bayesarb_kinematic.arena.light_intensity` (no shadows)."""
        return arena.light_intensity(self.scenario.goal, points, angles)

    # -- state -------------------------------------------------------------------------
    def _poses(self) -> list[Pose]:
        return [Pose(p[0], p[1], h) for p, h in zip(self._pos.tolist(), self._heading.tolist())]

    def _observation(self) -> Observation:
        poses = self._poses()
        return Observation(self.time, poses[0], dict(zip(self.body_names[1:], poses[1:])), done=self._done)

    @property
    def robot_pose(self) -> Pose:
        return Pose(float(self._pos[0, 0]), float(self._pos[0, 1]), float(self._heading[0]))

    @property
    def obstacle_poses(self) -> dict[str, Pose]:
        """The moving obstacles' current poses by name."""
        return dict(zip(self.body_names[1:], self._poses()[1:]))

    def body_pose(self, name: str) -> Pose:
        """The pose of ``"robot"`` or a moving obstacle by name."""
        if name not in self.body_names:
            raise UnknownNameError("body", name, self.body_names)
        i = self.body_names.index(name)
        return Pose(float(self._pos[i, 0]), float(self._pos[i, 1]), float(self._heading[i]))

    def body_radius(self, name: str) -> float:
        if name not in self.body_names:
            raise UnknownNameError("body", name, self.body_names)
        return float(self._radius[self.body_names.index(name)])

    def set_robot_pose(self, x: float, y: float, heading: float) -> None:
        """Place the controlled robot (tests and analysis scripts); no overlap check."""
        self._pos[0] = (x, y)
        self._heading[0] = heading

    def close(self) -> None:
        """Nothing to release."""
