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
    event ``Event("collision", body="robot", other=...)`` and ends the episode
    (``Observation.done``). A moving obstacle hitting a wall, a cylinder or another
    obstacle is not a failure: it is reported with ``body=<obstacle name>``, the obstacle
    stops at the contact and its motion is told (``notify_collision(other)`` when the
    motion has it) so that it turns away.

Light
    :meth:`KinematicWorld.light_intensity` models the goal light without occlusion:
    1.0 inside the lit area (``goal.radius``), outside it an inverse-square falloff of the
    3D distance to a light ``goal.light_height`` above the floor, continuous at the edge,
    times a cardioid ``(1 + cos phi) / 2`` for the sensor's facing, blended in over one
    lit-area radius outside the edge so the field stays continuous.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from bayesarb.errors import UnknownNameError
from bayesarb.interfaces import Event, MotorCommand, Observation, Pose, World
from bayesarb.scenario import Layout, Scenario, sample_layout

from . import geometry as geo

__all__ = ["KinematicWorld", "SAGITTA_TOLERANCE", "WALL_NAMES"]

SAGITTA_TOLERANCE = 5e-5
"""Largest distance (m) between an arc and the chord a sub-step moves a body along."""

WALL_NAMES = ("wall:south", "wall:east", "wall:north", "wall:west")
_BACKOFF = 1e-8  # m: a stopped body is left this far outside what it touched
_MAX_SUBSTEPS = 64
_EPS64 = float(np.finfo(float).eps)
#: at most this many (ray, body) pairs: the ray narrow phase runs on Python floats
_SCALAR_RAYS = 96
#: m: a (ray, body) pair is skipped when their bounding boxes are further apart than this
_BOX_MARGIN = 1e-9


def _wrap(a: np.ndarray) -> np.ndarray:
    return np.arctan2(np.sin(a), np.cos(a))


class KinematicWorld(World):
    """A numpy world for the scenario's arena; see the module docstring for the model.

    Besides the :class:`~bayesarb.interfaces.World` interface it exposes ``layout`` (the
    episode's :class:`~bayesarb.scenario.Layout`), ``obstacle_poses``, ``time``,
    ``robot_radius``, ``body_names``, ``segment_names`` and ``cylinder_names``.
    """

    name = "kinematic"

    def __init__(self, scenario: Scenario) -> None:
        from bayesarb.plugins import get_host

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
        e = self._seg_b - self._seg_a
        self._ax, self._ay = self._seg_a[:, 0].copy(), self._seg_a[:, 1].copy()
        self._ex, self._ey = e[:, 0].copy(), e[:, 1].copy()
        self._ax_l, self._ay_l = self._ax.tolist(), self._ay.tolist()
        self._ex_l, self._ey_l = self._ex.tolist(), self._ey.tolist()
        self._size = np.array([w, h], dtype=float)
        lo, hi = np.minimum(self._seg_a, self._seg_b), np.maximum(self._seg_a, self._seg_b)
        self._seg_boxes = [(a[0], b[0], a[1], b[1]) for a, b in zip(lo.tolist(), hi.tolist())]
        self._inner = len(scenario.arena.walls) > 0
        host = get_host()
        # resolve motion names now, so a typo fails when the world is built, not mid-run
        self._motion_items = [
            host.get("motion", spec.motion, key_path=f"moving_obstacles[{i}].motion", file=scenario.source)
            for i, spec in enumerate(scenario.moving_obstacles)
        ]
        g = scenario.goal
        self._goal = np.array([g.x, g.y], dtype=float)
        self._goal_xy = (float(g.x), float(g.y))
        self._light_consts = (g.x, g.y, g.intensity)
        self._light_geom = (g.radius, g.light_height * g.light_height,
                            g.radius * g.radius + g.light_height * g.light_height)
        self._size_list = (float(w), float(h))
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
        self._cyl_list = [(c.x, c.y, c.radius) for c in layout.cylinders]
        names = [m.name for m in layout.moving]
        self.body_names = ["robot", *names]
        self._pos = np.array([layout.robot[:2], *[(m.x, m.y) for m in layout.moving]], dtype=float)
        self._heading = np.array([layout.robot[2], *[m.heading for m in layout.moving]], dtype=float)
        self._radius = np.array([self.robot_radius, *[m.diameter / 2.0 for m in layout.moving]], dtype=float)
        self._cap = np.array([self.max_speed, *[max(m.speed, self.max_speed) for m in layout.moving]], dtype=float)
        self._cap_list = self._cap.tolist()
        self._radius_list = self._radius.tolist()
        spec_of = [k for k, spec in enumerate(s.moving_obstacles) for _ in range(spec.count)]
        self._motions: list[Any] = []
        for k, start in enumerate(layout.moving):
            motion = self._motion_items[spec_of[k]].factory(speed=start.speed, **dict(start.params))
            bind = getattr(motion, "bind", None)
            if callable(bind):
                bind(name=start.name, radius=start.diameter / 2.0, wheel_distance=self.wheel_distance, dt=self.dt)
            motion.reset(np.random.default_rng(np.random.SeedSequence([int(seed), 2, k])))
            self._motions.append(motion)
        self._steps = 0
        self.time = 0.0
        self._done = False
        return self._observation()

    def step(self, command: MotorCommand) -> tuple[Observation, list[Event]]:
        # A handful of bodies: the common step (nothing within reach) runs on Python
        # floats, with the same operations as the numpy code, so both give the same
        # floats; a step that may touch something goes to the vectorized sub-stepping.
        xy = self._pos.tolist()
        hd = self._heading.tolist()
        rows = [(command.left, command.right)]
        now = self.time
        for k, motion in enumerate(self._motions):
            p = xy[k + 1]
            c = motion.command(Pose(p[0], p[1], hd[k + 1]), self, now)
            rows.append((c.left, c.right))
        caps = self._cap_list
        wheels: list[tuple[float, float]] = []
        finite = math.isfinite
        for (left, right), cap in zip(rows, caps):
            if not (finite(left) and finite(right)):
                left, right = np.nan_to_num(np.array([left, right], dtype=float)).tolist()
            # np.minimum(np.maximum(w, -cap), cap)
            left = -cap if left < -cap else (cap if left > cap else left)
            right = -cap if right < -cap else (cap if right > cap else right)
            wheels.append((left, right))
        near = self._may_touch_py(wheels, xy)
        if near is None:
            contacts = self._drive_free_py(wheels, xy, hd)
        else:
            contacts = self._advance(np.array(wheels, dtype=float), *near)
        self._steps += 1
        self.time = self._steps * self.dt
        events: list[Event] = []
        for body, other in contacts:
            i = self.body_names.index(body)
            detail = {"x": float(self._pos[i, 0]), "y": float(self._pos[i, 1])}
            events.append(Event("collision", self.time, body=body, other=other, detail=detail))
            # tell each obstacle involved (also one that ran into the controlled robot)
            for name, what in ((body, other), (other[6:], "robot:" + body) if other.startswith("robot:") else ("", "")):
                if name and name != "robot":
                    notify = getattr(self._motions[self.body_names.index(name) - 1], "notify_collision", None)
                    if callable(notify):
                        notify(what)
        robot_hit = any(e.body == "robot" for e in events)
        obs = self._observation()
        d_goal = math.hypot(obs.robot.x - self._goal_xy[0], obs.robot.y - self._goal_xy[1])
        if d_goal <= self.scenario.goal.radius:
            events.append(Event("goal", self.time, detail={"distance": d_goal}))
        timeout = self.time >= self.scenario.time_limit - 1e-9
        if timeout:
            events.append(Event("timeout", self.time))
        self._done = self._done or robot_hit or timeout or d_goal <= self.scenario.goal.radius
        if self._done:
            obs = Observation(obs.time, obs.robot, obs.obstacles, done=True)
        return obs, events

    def _may_touch_py(self, wheels: list[tuple[float, float]],
                      xy: list[list[float]]) -> tuple[bool, bool, bool] | None:
        """:meth:`_may_touch` on Python floats. ``math.hypot`` may differ from
        ``numpy.hypot`` in the last bit, so a distance within 1e-12 of its threshold is
        decided by the numpy code instead."""
        half_dt = self.dt / 2.0
        reach = [abs(left + right) * half_dt + 1e-9 for left, right in wheels]
        radii = self._radius_list
        w, h = self._size_list
        seg = False
        for (x, y), r, q in zip(xy, radii, reach):
            # min(min(x, w - x), min(y, h - y)) - r <= q: some side within reach
            if x - r <= q or (w - x) - r <= q or y - r <= q or (h - y) - r <= q:
                seg = True
                break
        if self._inner and not seg:
            return self._may_touch(np.array(wheels, dtype=float))
        hypot = math.hypot
        cyl = False
        if self._cyl_list:
            for (x, y), r, q in zip(xy, radii, reach):
                m = min(hypot(x - cx, y - cy) - cr for cx, cy, cr in self._cyl_list) - r
                if abs(m - q) < 1e-12:
                    return self._may_touch(np.array(wheels, dtype=float))
                if m <= q:
                    cyl = True
        pair = False
        nb = len(xy)
        for i in range(nb):
            xi, yi = xy[i]
            for j in range(i + 1, nb):
                gap = hypot(xi - xy[j][0], yi - xy[j][1]) - (radii[i] + radii[j])
                limit = reach[i] + reach[j]
                if abs(gap - limit) < 1e-12:
                    return self._may_touch(np.array(wheels, dtype=float))
                if gap <= limit:
                    pair = True
        return (seg, cyl, pair) if (seg or cyl or pair) else None

    def _drive_free_py(self, wheels: list[tuple[float, float]], xy: list[list[float]],
                       hd: list[float]) -> list[tuple[str, str]]:
        """:meth:`_drive_free` on Python floats (the arc of :func:`geometry.arc_pose`)."""
        t = self.dt
        wd = self.wheel_distance
        pi = np.pi
        cos, sin = math.cos, math.sin
        pos, head = [], []
        for (left, right), (x, y), th in zip(wheels, xy, hd):
            v = (left + right) / 2.0
            omega = (right - left) / wd
            half = omega * t / 2.0
            z = pi * (half / pi)  # numpy.sinc(u) is sin(pi u) / (pi u), with eps for pi u == 0
            if z == 0.0:
                z = _EPS64
            chord = v * t * (sin(z) / z)
            mid = th + half
            pos.append((x + chord * cos(mid), y + chord * sin(mid)))
            head.append(th + 2.0 * half)
        self._pos = np.array(pos, dtype=float)
        self._heading = _wrap(np.array(head, dtype=float))
        return []

    # -- integration -----------------------------------------------------------------
    def _may_touch(self, wheels: np.ndarray) -> tuple[bool, bool, bool] | None:
        """Broad phase: which kinds of contact (segments, cylinders, pairs of robots) are
        possible within this step; ``None`` when none is.

        A body on an arc stays within its arc length ``|v| dt`` of where it starts, so if
        a clearance exceeds the reach of the bodies involved that contact is impossible.
        """
        reach = np.abs(wheels.sum(axis=1)) * (self.dt / 2.0) + 1e-9
        pos, r = self._pos, self._radius
        seg = bool((np.minimum(pos, self._size - pos).min(axis=1) - r <= reach).any())
        if self._inner and not seg:
            d = geo.point_segment_distance(pos, self._seg_a[4:], self._seg_b[4:])
            seg = bool((d.min(axis=1) - r <= reach).any())
        cyl = False
        if len(self._cyl_r):
            d = np.hypot(pos[:, 0, None] - self._cyl_c[:, 0], pos[:, 1, None] - self._cyl_c[:, 1]) - self._cyl_r
            cyl = bool((d.min(axis=1) - r <= reach).any())
        pair = False
        if len(r) > 1:
            gap = np.hypot(pos[:, 0, None] - pos[:, 0], pos[:, 1, None] - pos[:, 1]) - (r[:, None] + r)
            np.fill_diagonal(gap, np.inf)
            pair = bool((gap <= reach[:, None] + reach).any())
        return (seg, cyl, pair) if (seg or cyl or pair) else None

    def _drive_free(self, wheels: np.ndarray) -> list[tuple[str, str]]:
        """Every body on its exact arc: nothing is within reach (see :meth:`_may_touch`)."""
        v = wheels.sum(axis=1) / 2.0
        omega = (wheels[:, 1] - wheels[:, 0]) / self.wheel_distance
        x, y, th = geo.arc_pose(self._pos[:, 0], self._pos[:, 1], self._heading, v, omega, self.dt)
        self._pos = np.stack([x, y], axis=1)
        self._heading = _wrap(th)
        return []

    def _advance(self, wheels: np.ndarray, seg: bool = True, cyl: bool = True,
                 pair: bool = True) -> list[tuple[str, str]]:
        """Move every body one control step; return the contacts as (body, other).

        ``seg``, ``cyl``, ``pair`` say which kinds of contact the broad phase allows.
        """
        dt = self.dt
        v = wheels.sum(axis=1) / 2.0
        omega = (wheels[:, 1] - wheels[:, 0]) / self.wheel_distance
        # sagitta of one sub-step's arc: R (1 - cos(dtheta / 2)) <= |v omega| (dt / n)^2 / 8
        bend = float(np.max(np.abs(v * omega))) * dt * dt / 8.0
        n = 1 if bend <= SAGITTA_TOLERANCE else min(_MAX_SUBSTEPS, math.ceil(math.sqrt(bend / SAGITTA_TOLERANCE)))
        x0, y0, th0 = self._pos[:, 0].copy(), self._pos[:, 1].copy(), self._heading.copy()
        nb = len(v)
        progress = np.zeros(nb)           # fraction of the control step each body has driven
        stopped = np.zeros(nb, dtype=bool)
        contacts: list[tuple[str, str]] = []
        seen: set[tuple[str, str]] = set()
        for j in range(n):
            s1 = (j + 1) / n
            xe, ye, _ = geo.arc_pose(x0, y0, th0, v, omega, s1 * dt)
            disp = np.stack([xe, ye], axis=1) - self._pos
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
                tol = t_min + 1e-12
                for b in np.nonzero(moving)[0]:
                    for i in np.nonzero(t_seg[b] <= tol)[0]:
                        self._add(contacts, seen, self.body_names[b], self.segment_names[i])
                        hit_now[b] = True
                    for i in np.nonzero(t_cyl[b] <= tol)[0]:
                        self._add(contacts, seen, self.body_names[b], self.cylinder_names[i])
                        hit_now[b] = True
                for b, c in zip(*np.nonzero(np.triu(t_pair <= tol, 1))):
                    hit_now[b] = hit_now[c] = True
                    nb_, nc_ = self.body_names[b], self.body_names[c]
                    if nb_ == "robot":
                        self._add(contacts, seen, "robot", f"robot:{nc_}")
                    elif nc_ == "robot":
                        self._add(contacts, seen, "robot", f"robot:{nb_}")
                    else:
                        self._add(contacts, seen, nb_, f"robot:{nc_}")
                        self._add(contacts, seen, nc_, f"robot:{nb_}")
                stopped |= hit_now
                disp = disp * (1.0 - frac[:, None])
                disp[stopped] = 0.0
        # headings follow each body's progress along its own arc
        self._heading = _wrap(th0 + omega * dt * np.where(stopped, progress, 1.0))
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
        An origin inside a disc gives distance 0.
        """
        o = np.asarray(origins, dtype=float).reshape(-1, 2)
        ang = np.asarray(angles, dtype=float).reshape(-1, 1)
        if len(o) != len(ang):
            if len(o) != 1:
                raise ValueError(f"ray_distances: {len(o)} origins for {len(ang)} angles")
            o = np.broadcast_to(o, (len(ang), 2))
        if include_robots and exclude and exclude not in self.body_names:
            raise UnknownNameError("body", exclude, self.body_names)
        ox_l, oy_l = o[:, 0].tolist(), o[:, 1].tolist()
        segs, discs = self._broad_phase(ox_l, oy_l, max_range, exclude, include_robots)
        if not segs and not discs:
            return np.full(len(o), np.inf)
        if len(o) * (len(segs) + len(discs)) <= _SCALAR_RAYS:
            a_l = ang.ravel().tolist()
            return np.array(self._narrow_py(ox_l, oy_l, [math.cos(a) for a in a_l], [math.sin(a) for a in a_l],
                                            max_range, segs, discs))
        best = np.full(len(o), np.inf)
        c, sn = np.cos(ang), np.sin(ang)
        ox, oy = o[:, 0:1], o[:, 1:2]
        if segs:
            # solve o + s u = a + t e, written out: this is the hot path of every sensor
            ax, ay, ex, ey = self._ax[segs], self._ay[segs], self._ex[segs], self._ey[segs]
            wx, wy = ax - ox, ay - oy
            denom = c * ey - sn * ex
            with np.errstate(all="ignore"):  # parallel rays: inf or nan, rejected below
                dist = (wx * ey - wy * ex) / denom
                t = (wx * sn - wy * c) / denom
            dist[~((dist >= 0.0) & (t >= 0.0) & (t <= 1.0))] = np.inf
            best = dist.min(axis=1)
        if discs:
            d = np.array(discs)
            qx, qy, rad = ox - d[:, 0], oy - d[:, 1], d[:, 2]
            b = qx * c + qy * sn
            cc = qx * qx + qy * qy - rad * rad
            disc = b * b - cc
            hit = -b - np.sqrt(np.maximum(disc, 0.0))
            hit[(disc < 0.0) | (hit < 0.0)] = np.inf
            hit[cc <= 0.0] = 0.0
            best = np.minimum(best, hit.min(axis=1))
        return np.where(best <= max_range, best, np.inf)

    def ray_distances_list(self, xs: list[float], ys: list[float], angles: list[float], max_range: float,
                           exclude: str = "robot", include_robots: bool = True,
                           cosines: list[float] | None = None, sines: list[float] | None = None) -> list[float]:
        """:meth:`ray_distances` for a few rays given as Python lists (origins ``xs``,
        ``ys`` and ``angles``, one per ray), returning a list: the same floats without the
        conversions to and from arrays. The Khepera kit's sensors and motions use it when
        a world has it. A caller that has ``math.cos``/``math.sin`` of the angles already
        (for the origins) may pass them as ``cosines``/``sines``."""
        if not len(xs) == len(ys) == len(angles):
            raise ValueError(f"ray_distances_list: {len(xs)}, {len(ys)} and {len(angles)} values")
        if include_robots and exclude and exclude not in self.body_names:
            raise UnknownNameError("body", exclude, self.body_names)
        if not xs:
            return []
        segs, discs = self._broad_phase(xs, ys, max_range, exclude, include_robots)
        if not segs and not discs:
            return [math.inf] * len(xs)
        if len(xs) * (len(segs) + len(discs)) <= _SCALAR_RAYS:
            if cosines is None or sines is None:
                cosines, sines = [math.cos(a) for a in angles], [math.sin(a) for a in angles]
            return self._narrow_py(xs, ys, cosines, sines, max_range, segs, discs)
        return self.ray_distances(np.column_stack([xs, ys]), np.array(angles, dtype=float), max_range, exclude,
                                  include_robots).tolist()

    def _broad_phase(self, ox_l: list[float], oy_l: list[float], max_range: float, exclude: str,
                     include_robots: bool) -> tuple[list[int], list[tuple[float, float, float]]]:
        """The segments (indices) and discs whose bounding box meets the rays' reach, in
        plain Python (a handful of bodies: cheaper than numpy calls). With short sensor
        rays that leaves none, one or two, and only those go to the narrow phase."""
        lx, ly = min(ox_l) - max_range, min(oy_l) - max_range
        hx, hy = max(ox_l) + max_range, max(oy_l) + max_range
        segs = [i for i, (x0, x1, y0, y1) in enumerate(self._seg_boxes) if x0 <= hx and x1 >= lx and y0 <= hy and y1 >= ly]
        discs = [d for d in self._cyl_list if d[0] - d[2] <= hx and d[0] + d[2] >= lx and d[1] - d[2] <= hy
                 and d[1] + d[2] >= ly]
        if include_robots:
            for name, (x, y), r in zip(self.body_names, self._pos.tolist(), self._radius_list):
                if name != exclude and x - r <= hx and x + r >= lx and y - r <= hy and y + r >= ly:
                    discs.append((x, y, r))
        return segs, discs

    def _narrow_py(self, ox_l: list[float], oy_l: list[float], cos_l: list[float], sin_l: list[float],
                   max_range: float, segs: list[int], discs: list[tuple[float, float, float]]) -> list[float]:
        """The narrow phase of :meth:`ray_distances` on Python floats, term by term as the
        numpy code (so the same floats): for a few rays and bodies it is the cheaper one.

        A (ray, body) pair whose bounding boxes are apart (by more than :data:`_BOX_MARGIN`,
        far above rounding) is skipped: any hit within ``max_range`` lies in both boxes,
        so a skipped pair could only have given a value past the range, which is dropped."""
        inf = math.inf
        sqrt = math.sqrt
        m = _BOX_MARGIN
        boxes = self._seg_boxes
        seg_terms = [(self._ax_l[i], self._ay_l[i], self._ex_l[i], self._ey_l[i], *boxes[i]) for i in segs]
        disc_terms = [(dx, dy, rad, dx - rad, dx + rad, dy - rad, dy + rad) for dx, dy, rad in discs]
        out = []
        for ox, oy, c, sn in zip(ox_l, oy_l, cos_l, sin_l):
            px, py = ox + max_range * c, oy + max_range * sn
            lx, hx = (ox - m, px + m) if ox <= px else (px - m, ox + m)
            ly, hy = (oy - m, py + m) if oy <= py else (py - m, oy + m)
            best = inf
            for ax, ay, ex, ey, x0, x1, y0, y1 in seg_terms:
                if x0 > hx or x1 < lx or y0 > hy or y1 < ly:
                    continue
                denom = c * ey - sn * ex
                if denom == 0.0:  # parallel: numpy gives inf or nan here, rejected
                    continue
                wx, wy = ax - ox, ay - oy
                dist = (wx * ey - wy * ex) / denom
                t = (wx * sn - wy * c) / denom
                if dist >= 0.0 and t >= 0.0 and t <= 1.0 and dist < best:
                    best = dist
            for dx, dy, rad, x0, x1, y0, y1 in disc_terms:
                if x0 > hx or x1 < lx or y0 > hy or y1 < ly:
                    continue
                qx, qy = ox - dx, oy - dy
                b = qx * c + qy * sn
                cc = qx * qx + qy * qy - rad * rad
                disc = b * b - cc
                if cc <= 0.0:
                    hit = 0.0
                else:
                    if disc < 0.0:
                        continue
                    hit = -b - sqrt(disc)
                    if hit < 0.0:
                        continue
                if hit < best:
                    best = hit
            out.append(best if best <= max_range else inf)
        return out

    def light_intensity(self, points: np.ndarray, angles: np.ndarray) -> np.ndarray:
        """Light in ``[0, 1]`` from the goal light at ``points (n, 2)`` for sensors facing ``angles``.

        No occlusion: bodies do not cast shadows (see the module docstring for the model).
        """
        g = self.scenario.goal
        pts = np.asarray(points, dtype=float).reshape(-1, 2)
        ang = np.asarray(angles, dtype=float).reshape(-1)
        if len(ang) <= 16 and len(pts) == len(ang):
            a_l = ang.tolist()
            return np.array(self._light_py(pts[:, 0].tolist(), pts[:, 1].tolist(), [math.cos(a) for a in a_l],
                                           [math.sin(a) for a in a_l]))
        dx, dy = g.x - pts[:, 0], g.y - pts[:, 1]
        d2 = dx * dx + dy * dy
        d = np.sqrt(d2)
        R, h2 = g.radius, g.light_height * g.light_height
        # (R^2 + h^2) / (d^2 + h^2) >= 1 exactly when d <= R, so the minimum is the lit area's 1
        falloff = np.minimum(1.0, (R * R + h2) / (d2 + h2))
        facing = 0.5 + 0.5 * (np.cos(ang) * dx + np.sin(ang) * dy) / np.maximum(d, 1e-12)
        blend = np.minimum(np.maximum((d - R) / R, 0.0), 1.0)  # 0 at the lit area's edge, 1 one radius out
        return np.minimum(np.maximum(g.intensity * falloff * (1.0 - blend * (1.0 - facing)), 0.0), 1.0)

    def light_intensity_list(self, xs: list[float], ys: list[float], angles: list[float],
                             cosines: list[float] | None = None, sines: list[float] | None = None) -> list[float]:
        """:meth:`light_intensity` for a few sensors given as Python lists (positions ``xs``,
        ``ys`` and facing ``angles``), returning a list: the same floats without array
        conversions. The Khepera light sensor uses it when a world has it. A caller that
        has ``math.cos``/``math.sin`` of the angles already may pass them."""
        if not len(xs) == len(ys) == len(angles):
            raise ValueError(f"light_intensity_list: {len(xs)}, {len(ys)} and {len(angles)} values")
        if cosines is None or sines is None:
            cosines, sines = [math.cos(a) for a in angles], [math.sin(a) for a in angles]
        return self._light_py(xs, ys, cosines, sines)

    def _light_py(self, xs: list[float], ys: list[float], cos_l: list[float], sin_l: list[float]) -> list[float]:
        """:meth:`light_intensity` on Python floats for a few sensors (the same floats).

        ``min``/``max`` are written as comparisons (cheaper); for numbers they pick the
        same value as numpy's ``minimum``/``maximum``, signed zeros included."""
        gx, gy, gi = self._light_consts
        R, h2, top = self._light_geom
        sqrt = math.sqrt
        out = []
        for px, py, c, sn in zip(xs, ys, cos_l, sin_l):
            dx, dy = gx - px, gy - py
            d2 = dx * dx + dy * dy
            d = sqrt(d2)
            falloff = top / (d2 + h2)
            if falloff > 1.0:
                falloff = 1.0
            facing = 0.5 + 0.5 * (c * dx + sn * dy) / (d if d >= 1e-12 else 1e-12)
            blend = (d - R) / R
            blend = blend if blend >= 0.0 else 0.0
            blend = blend if blend <= 1.0 else 1.0
            v = gi * falloff * (1.0 - blend * (1.0 - facing))
            v = v if v >= 0.0 else 0.0
            out.append(v if v <= 1.0 else 1.0)
        return out

    # -- state -------------------------------------------------------------------------
    def _poses(self) -> list[Pose]:
        return [Pose(float(p[0]), float(p[1]), float(h)) for p, h in zip(self._pos, self._heading)]

    def _observation(self) -> Observation:
        poses = [Pose(p[0], p[1], h) for p, h in zip(self._pos.tolist(), self._heading.tolist())]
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

