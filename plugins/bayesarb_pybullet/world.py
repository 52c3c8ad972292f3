"""The pybullet world: the same scenario as the kinematic world, simulated by Bullet.

Bodies: a plane (visual only), the pen's four walls and the inner walls as boxes, the
static cylinders, the controlled robot and the moving obstacles as cylinder bodies.
The robot and the obstacles are *driven kinematically*: before every physics step
their base velocity is set from the wheel speeds (linear ``(vl + vr) / 2`` along the
heading, yaw rate ``(vr - vl) / wheel_distance``), Bullet integrates and its contact
solver keeps bodies from passing through each other. Roll, pitch and height are locked
(reset whenever a contact disturbed them), gravity is off and friction is zero, so a
body stays a disc sliding on the plane, as in the kinematic world.

Sensors are shared code (the Khepera kit): they ask :meth:`PybulletWorld.ray_distances`
and :meth:`PybulletWorld.light_intensity`, both answered with ``rayTestBatch``.

pybullet is imported by this module; the plugin's ``__init__`` imports this module
only when a world is built.
"""

from __future__ import annotations

import math
import os
import warnings
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np

from bayesarb.errors import ScenarioError
from bayesarb.interfaces import Event, MotorCommand, Observation, Pose, World
from bayesarb.plugins import get_host
from bayesarb.scenario import Layout, Scenario, sample_layout

from . import GUI_ENV
from ._quiet import quiet_c_output

with quiet_c_output():  # the banner is printed at import
    import pybullet as _pb

__all__ = ["PybulletWorld", "WALL_THICKNESS", "INNER_WALL_THICKNESS", "RAY_HEIGHT"]

#: thickness of the pen's outer walls (outside the arena, so it changes nothing inside)
WALL_THICKNESS = 0.02
#: inner walls are segments in the scenario; here they are boxes this thick, centred
#: on the segment (rays and bodies meet them half of it earlier than a segment)
INNER_WALL_THICKNESS = 0.002
WALL_HEIGHT = 0.06
CYLINDER_HEIGHT = 0.06
ROBOT_HEIGHT = 0.03
#: moving bodies float this far above the plane: no contact with it, nothing to drag
LIFT = 0.001
#: every ray is cast horizontally at this height, through the middle of every body
RAY_HEIGHT = LIFT + ROBOT_HEIGHT / 2
#: rays start this far behind their origin so that an origin on or just inside a
#: surface (a sensor touching a wall) still sees that surface, at distance 0; it is
#: below half the thinnest body, so a ray cannot enter and leave a body in it
RAY_BACKSTEP = 0.0009
SOLVER_ITERATIONS = 10

_STATIC_GROUP = 1
_ALL = 0x7FFFFFFF
_MAX_GROUP_BIT = 30
_WALL_NAMES = ("south", "east", "north", "west")


@dataclass
class _Mover:
    """A driven body: the controlled robot or a moving obstacle."""

    name: str          # "robot" or the obstacle's name
    label: str         # what another body's event calls it ("robot:<name>")
    body: int
    group: int
    radius: float
    wheel_distance: float
    x: float
    y: float
    heading: float
    motion: Any = None
    left: float = 0.0
    right: float = 0.0
    stopped: bool = False


def _want_gui(gui: bool | None) -> bool:
    if gui is None:
        gui = os.environ.get(GUI_ENV, "") not in ("", "0")
    if not gui:
        return False
    if os.name == "posix" and not os.environ.get("DISPLAY") and not os.environ.get("WAYLAND_DISPLAY"):
        warnings.warn("pybullet GUI requested but no display is available; running headless (DIRECT)",
                      RuntimeWarning, stacklevel=3)
        return False
    return True


class PybulletWorld(World):
    """A :class:`~bayesarb.interfaces.World` simulated by pybullet.

    Args:
        scenario: a validated scenario; every scenario file runs unchanged.
        gui: open the pybullet GUI. ``None`` (default) follows the environment variable
            ``BAYESARB_PYBULLET_GUI=1``; without a display it falls back to headless
            with a warning.

    Attributes beyond :class:`World`: ``layout`` (the episode's
    :class:`~bayesarb.scenario.Layout` from :func:`~bayesarb.scenario.sample_layout`,
    so both worlds show the same layout for a seed), ``obstacle_poses``, ``time``,
    ``physics_dt`` and ``substeps`` (physics steps per control step).
    """

    name = "pybullet"

    def __init__(self, scenario: Scenario, gui: bool | None = None) -> None:
        self.scenario = scenario
        self.dt = float(scenario.control_step)
        physics = scenario.physics_step if scenario.physics_step is not None else self.dt / 10
        if physics > self.dt + 1e-12:
            raise ScenarioError(f"physics_step {physics} is longer than control_step {self.dt}",
                                file=scenario.source, key_path="physics_step")
        # a whole number of physics steps per control step, so control ticks stay exact
        self.substeps = max(1, int(round(self.dt / physics)))
        self.physics_dt = self.dt / self.substeps
        self._client = -1
        self._closed = False
        self.gui = False
        host = get_host()
        # motions are built once (unknown names fail here, before any episode)
        self._motion_items = []
        for i, spec in enumerate(scenario.moving_obstacles):
            item = host.get("motion", spec.motion, file=scenario.source, key_path=f"moving_obstacles[{i}].motion")
            self._motion_items.extend([item] * spec.count)
        self._connect(_want_gui(gui))
        self.reset(scenario.seed)

    # -- client ----------------------------------------------------------------------
    def _connect(self, gui: bool) -> None:
        with quiet_c_output():  # DIRECT prints "argv[0]=" on connect
            cid = -1
            if gui:
                cid = _pb.connect(_pb.GUI)
                if cid < 0:
                    warnings.warn("pybullet GUI could not be opened; running headless (DIRECT)",
                                  RuntimeWarning, stacklevel=3)
            if cid < 0:
                cid = _pb.connect(_pb.DIRECT)
        if cid < 0:
            raise RuntimeError("pybullet: could not connect a physics client")
        self._client = cid
        self.gui = bool(gui and _pb.getConnectionInfo(cid)["connectionMethod"] == _pb.GUI)

    @property
    def client_id(self) -> int:
        """The pybullet physics client id of this world (``-1`` once closed)."""
        return self._client

    def close(self) -> None:
        """Disconnect the physics client. Safe to call more than once."""
        if self._closed:
            return
        self._closed = True
        cid, self._client = self._client, -1
        if cid >= 0:
            try:
                if _pb.getConnectionInfo(cid)["isConnected"]:
                    _pb.disconnect(cid)
            except Exception:  # interpreter shutdown: the module may be half torn down
                pass

    def __enter__(self) -> "PybulletWorld":
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()

    def __del__(self) -> None:
        try:
            self.close()
        except Exception:  # never raise from a finaliser
            pass

    def _check_open(self) -> None:
        if self._closed:
            raise RuntimeError("this pybullet world is closed")

    # -- building --------------------------------------------------------------------
    def reset(self, seed: int) -> Observation:
        """New episode: reset the simulation in the same client and rebuild every body."""
        self._check_open()
        s = self.scenario
        c = self._client
        self.seed = int(seed)
        self.layout: Layout = sample_layout(s, self.seed)
        _pb.resetSimulation(physicsClientId=c)
        _pb.setGravity(0, 0, 0, physicsClientId=c)
        _pb.setTimeStep(self.physics_dt, physicsClientId=c)
        _pb.setPhysicsEngineParameter(
            fixedTimeStep=self.physics_dt,
            numSubSteps=0,
            numSolverIterations=SOLVER_ITERATIONS,
            deterministicOverlappingPairs=1,
            enableFileCaching=0,
            physicsClientId=c,
        )
        if self.gui:
            _pb.configureDebugVisualizer(_pb.COV_ENABLE_RENDERING, 0, physicsClientId=c)
        self._names: dict[int, str] = {}
        self._build_static()
        self._build_movers()
        if self.gui:
            _pb.configureDebugVisualizer(_pb.COV_ENABLE_RENDERING, 1, physicsClientId=c)
            _pb.resetDebugVisualizerCamera(1.2 * max(s.arena.width, s.arena.height), 0, -89.9,
                                           [s.arena.width / 2, s.arena.height / 2, 0], physicsClientId=c)
        self._ticks = 0
        self.time = 0.0
        self._done = False
        return self._observation()

    def _box(self, name: str, cx: float, cy: float, half_x: float, half_y: float, yaw: float) -> None:
        c = self._client
        shape = _pb.createCollisionShape(_pb.GEOM_BOX, halfExtents=[half_x, half_y, WALL_HEIGHT / 2],
                                         physicsClientId=c)
        visual = -1
        if self.gui:
            visual = _pb.createVisualShape(_pb.GEOM_BOX, halfExtents=[half_x, half_y, WALL_HEIGHT / 2],
                                           rgbaColor=[0.55, 0.5, 0.45, 1], physicsClientId=c)
        body = _pb.createMultiBody(0, shape, visual, [cx, cy, WALL_HEIGHT / 2],
                                   _pb.getQuaternionFromEuler([0, 0, yaw]), useMaximalCoordinates=True,
                                   physicsClientId=c)
        self._static_body(body, name)

    def _static_body(self, body: int, name: str) -> None:
        _pb.setCollisionFilterGroupMask(body, -1, _STATIC_GROUP, _ALL, physicsClientId=self._client)
        _pb.changeDynamics(body, -1, lateralFriction=0, spinningFriction=0, rollingFriction=0, restitution=0,
                           physicsClientId=self._client)
        self._names[body] = name

    def _build_static(self) -> None:
        s = self.scenario
        c = self._client
        w, h, t = s.arena.width, s.arena.height, WALL_THICKNESS
        plane = _pb.createCollisionShape(_pb.GEOM_PLANE, physicsClientId=c)
        plane_body = _pb.createMultiBody(0, plane, -1, [0, 0, 0], useMaximalCoordinates=True, physicsClientId=c)
        # the plane collides with nothing (bodies float above it); it is there for the GUI
        _pb.setCollisionFilterGroupMask(plane_body, -1, 0, 0, physicsClientId=c)
        # outer walls lie outside [0, w] x [0, h]; they overlap at the corners
        self._box("wall:south", w / 2, -t / 2, w / 2 + t, t / 2, 0.0)
        self._box("wall:east", w + t / 2, h / 2, t / 2, h / 2 + t, 0.0)
        self._box("wall:north", w / 2, h + t / 2, w / 2 + t, t / 2, 0.0)
        self._box("wall:west", -t / 2, h / 2, t / 2, h / 2 + t, 0.0)
        for i, ((ax, ay), (bx, by)) in enumerate(s.arena.walls):
            length = math.hypot(bx - ax, by - ay)
            self._box(f"wall:inner{i}", (ax + bx) / 2, (ay + by) / 2, max(length / 2, INNER_WALL_THICKNESS / 2),
                      INNER_WALL_THICKNESS / 2, math.atan2(by - ay, bx - ax))
        for cyl in self.layout.cylinders:
            shape = _pb.createCollisionShape(_pb.GEOM_CYLINDER, radius=cyl.radius, height=CYLINDER_HEIGHT,
                                             physicsClientId=c)
            visual = -1
            if self.gui:
                visual = _pb.createVisualShape(_pb.GEOM_CYLINDER, radius=cyl.radius, length=CYLINDER_HEIGHT,
                                               rgbaColor=[0.95, 0.95, 0.95, 1], physicsClientId=c)
            body = _pb.createMultiBody(0, shape, visual, [cyl.x, cyl.y, CYLINDER_HEIGHT / 2],
                                       useMaximalCoordinates=True, physicsClientId=c)
            self._static_body(body, cyl.name)
        if self.gui:
            g = s.goal
            lit = _pb.createVisualShape(_pb.GEOM_CYLINDER, radius=g.radius, length=0.002,
                                        rgbaColor=[1, 0.9, 0.2, 0.5], physicsClientId=c)
            _pb.createMultiBody(0, -1, lit, [g.x, g.y, 0.001], physicsClientId=c)

    def _mover(self, name: str, label: str, bit: int, diameter: float, wheel_distance: float,
               pose: Sequence[float], rgba: Sequence[float]) -> _Mover:
        c = self._client
        r = diameter / 2
        shape = _pb.createCollisionShape(_pb.GEOM_CYLINDER, radius=r, height=ROBOT_HEIGHT, physicsClientId=c)
        visual = -1
        if self.gui:
            visual = _pb.createVisualShape(_pb.GEOM_CYLINDER, radius=r, length=ROBOT_HEIGHT, rgbaColor=list(rgba),
                                           physicsClientId=c)
        x, y, heading = (float(v) for v in pose)
        body = _pb.createMultiBody(0.08, shape, visual, [x, y, RAY_HEIGHT], _yaw_quat(heading),
                                   useMaximalCoordinates=True, physicsClientId=c)
        group = 1 << bit
        _pb.setCollisionFilterGroupMask(body, -1, group, _ALL, physicsClientId=c)
        _pb.changeDynamics(body, -1, lateralFriction=0, spinningFriction=0, rollingFriction=0, restitution=0,
                           linearDamping=0, angularDamping=0, activationState=_pb.ACTIVATION_STATE_DISABLE_SLEEPING,
                           physicsClientId=c)
        self._names[body] = label
        return _Mover(name, label, body, group, r, wheel_distance, x, y, heading)

    def _build_movers(self) -> None:
        s = self.scenario
        self._robot = self._mover("robot", "robot", 1, s.robot.diameter, s.robot.wheel_distance, self.layout.robot,
                                  (0.2, 0.4, 0.9, 1))
        self._obstacles: list[_Mover] = []
        for k, (start, item) in enumerate(zip(self.layout.moving, self._motion_items)):
            # one collision group bit per moving body so its own rays can skip it; beyond
            # 29 obstacles the last bit is shared (those obstacles do not see each other)
            bit = min(2 + k, _MAX_GROUP_BIT)
            wheel = s.robot.wheel_distance * start.diameter / s.robot.diameter
            mover = self._mover(start.name, f"robot:{start.name}", bit, start.diameter, wheel,
                                (start.x, start.y, start.heading), (0.85, 0.25, 0.2, 1))
            mover.motion = item.factory(speed=start.speed, **dict(start.params))
            mover.motion.reset(np.random.default_rng(np.random.SeedSequence([self.seed, 2, k])))
            self._obstacles.append(mover)
        self._movers = [self._robot, *self._obstacles]
        self._by_name = {m.name: m for m in self._movers}
        self._static_mask = _STATIC_GROUP

    # -- state -----------------------------------------------------------------------
    @property
    def robot_pose(self) -> Pose:
        r = self._robot
        return Pose(r.x, r.y, r.heading)

    @property
    def obstacle_poses(self) -> dict[str, Pose]:
        return {m.name: Pose(m.x, m.y, m.heading) for m in self._obstacles}

    def _observation(self) -> Observation:
        return Observation(time=self.time, robot=self.robot_pose, obstacles=self.obstacle_poses, done=self._done)

    # -- stepping --------------------------------------------------------------------
    def step(self, command: MotorCommand) -> tuple[Observation, list[Event]]:
        """One control step: obstacles choose their commands, then ``substeps`` physics steps."""
        self._check_open()
        c = self._client
        time_now = self.time
        robot = self._robot
        robot.left, robot.right = float(command.left), float(command.right)
        for m in self._obstacles:
            cmd = m.motion.command(Pose(m.x, m.y, m.heading), self, time_now)
            m.left, m.right = float(cmd.left), float(cmd.right)
        for m in self._movers:
            m.stopped = False
        events: list[Event] = []
        seen: set[tuple[str, str]] = set()
        pdt = self.physics_dt
        for sub in range(self.substeps):
            t_sub = (self._ticks * self.substeps + sub + 1) * pdt
            for m in self._movers:
                if m.stopped:
                    _pb.resetBaseVelocity(m.body, (0, 0, 0), (0, 0, 0), physicsClientId=c)
                    continue
                v = 0.5 * (m.left + m.right)
                w = (m.right - m.left) / m.wheel_distance
                # Bullet moves the body in a straight line per step; aiming that line along
                # the chord of the wheel-speed arc makes each step end on the exact arc
                half = 0.5 * w * pdt
                chord = v * (math.sin(half) / half if abs(half) > 1e-9 else 1.0)
                a = m.heading + half
                _pb.resetBaseVelocity(m.body, (chord * math.cos(a), chord * math.sin(a), 0.0), (0.0, 0.0, w),
                                      physicsClientId=c)
            _pb.stepSimulation(physicsClientId=c)
            touched = self._contacts()
            for m in self._movers:
                self._read_pose(m, locked=m.body in touched)
            for a, b in sorted(touched_pairs(touched)):
                self._collision(a, b, t_sub, events, seen)
        self._ticks += 1
        self.time = self._ticks * self.dt
        g = self.scenario.goal
        if math.hypot(robot.x - g.x, robot.y - g.y) <= g.radius:
            events.append(Event("goal", self.time, "robot", "goal"))
            self._done = True
        if self.time >= self.scenario.time_limit - 1e-9:
            events.append(Event("timeout", self.time, "robot"))
            self._done = True
        return self._observation(), events

    def _contacts(self) -> dict[int, set[int]]:
        """Bodies in contact after this physics step: body -> the bodies it touched.

        A contact counts when the solver had to push (normal force > 0: the bodies were
        driven into each other) or the shapes overlap (negative distance).
        """
        touched: dict[int, set[int]] = {}
        for point in _pb.getContactPoints(physicsClientId=self._client):
            if point[9] > 0.0 or point[8] < 0.0:
                a, b = point[1], point[2]
                touched.setdefault(a, set()).add(b)
                touched.setdefault(b, set()).add(a)
        return touched

    def _read_pose(self, m: _Mover, locked: bool) -> None:
        c = self._client
        (x, y, z), (qx, qy, qz, qw) = _pb.getBasePositionAndOrientation(m.body, physicsClientId=c)
        heading = math.atan2(2.0 * (qw * qz + qx * qy), 1.0 - 2.0 * (qy * qy + qz * qz))
        m.x, m.y, m.heading = x, y, heading
        if locked or abs(z - RAY_HEIGHT) > 1e-7 or abs(qx) + abs(qy) > 1e-9:
            # a contact tipped or lifted the disc: put it back upright on its plane
            _pb.resetBasePositionAndOrientation(m.body, (x, y, RAY_HEIGHT), _yaw_quat(heading), physicsClientId=c)

    def _collision(self, a: int, b: int, time: float, events: list[Event], seen: set[tuple[str, str]]) -> None:
        names = self._names
        for body, other in ((a, b), (b, a)):
            label = names.get(body, "")
            mover = self._mover_of(body)
            if mover is None:
                continue
            # the controlled robot's contact with an obstacle is the robot's event only
            if mover is not self._robot and other == self._robot.body:
                mover.stopped = True
                continue
            mover.stopped = True
            key = (mover.name, names.get(other, f"body{other}"))
            if key in seen:
                continue
            seen.add(key)
            del label
            events.append(Event("collision", time, mover.name, key[1]))
            if mover is self._robot:
                self._done = True

    def _mover_of(self, body: int) -> _Mover | None:
        for m in self._movers:
            if m.body == body:
                return m
        return None

    # -- sensing ---------------------------------------------------------------------
    def _ray_mask(self, exclude: str | None, include_robots: bool) -> int:
        if not include_robots:
            return self._static_mask
        mask = _ALL
        if exclude:
            m = self._by_name.get(exclude)
            if m is not None:
                mask &= ~m.group
        return mask

    def ray_distances(self, origins: np.ndarray, angles: np.ndarray, max_range: float, exclude: str = "robot",
                      include_robots: bool = True) -> np.ndarray:
        """Distance along each ray to the first body hit (``inf`` beyond ``max_range``).

        One ``rayTestBatch`` at :data:`RAY_HEIGHT`; ``exclude`` names a moving body the
        rays skip (its collision group is masked out); ``include_robots=False`` sees
        walls and cylinders only (wanderers do not sense robots).
        """
        self._check_open()
        origins = np.asarray(origins, dtype=float).reshape(-1, 2)
        angles = np.asarray(angles, dtype=float).reshape(-1)
        n = len(origins)
        if n == 0:
            return np.zeros(0)
        direction = np.stack([np.cos(angles), np.sin(angles)], axis=1)
        length = float(max_range) + RAY_BACKSTEP
        start = np.empty((n, 3))
        start[:, :2] = origins - RAY_BACKSTEP * direction
        start[:, 2] = RAY_HEIGHT
        end = start.copy()
        end[:, :2] += length * direction
        hits = _pb.rayTestBatch(start.tolist(), end.tolist(), collisionFilterMask=self._ray_mask(exclude, include_robots),
                                physicsClientId=self._client)
        out = np.full(n, np.inf)
        for i, hit in enumerate(hits):
            if hit[0] >= 0:
                out[i] = max(0.0, hit[2] * length - RAY_BACKSTEP)
        return out

    def light_intensity(self, points: np.ndarray, angles: np.ndarray) -> np.ndarray:
        """Light (0..1) reaching each point from the goal light, for a sensor facing ``angles``.

        The unoccluded response is the kinematic world's model; whether a body shades
        the point is one ``rayTestBatch`` from each point towards the light.
        """
        self._check_open()
        points = np.asarray(points, dtype=float).reshape(-1, 2)
        angles = np.asarray(angles, dtype=float).reshape(-1)
        g = self.scenario.goal
        dx = g.x - points[:, 0]
        dy = g.y - points[:, 1]
        d = np.hypot(dx, dy)
        toward = np.arctan2(dy, dx)
        facing = np.cos(toward - angles)
        intensity = np.clip(np.where(d <= g.radius, 1.0, (g.radius / np.maximum(d, 1e-12)) ** 2) * g.intensity, 0, 1)
        intensity *= np.clip(0.5 + 0.5 * facing, 0.0, 1.0)
        return intensity


def touched_pairs(touched: dict[int, set[int]]) -> set[tuple[int, int]]:
    """Each unordered contact pair once, as ``(smaller id, larger id)``."""
    return {(min(a, b), max(a, b)) for a, others in touched.items() for b in others}


def _yaw_quat(heading: float) -> tuple[float, float, float, float]:
    return (0.0, 0.0, math.sin(heading / 2), math.cos(heading / 2))
