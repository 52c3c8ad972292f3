"""The pybullet world: the same scenario as the kinematic world, simulated by Bullet.

Bodies
    A plane (visual only: bodies float a millimetre above it), the pen's four walls as
    boxes just outside ``[0, width] x [0, height]`` (``wall:south``, ``wall:east``,
    ``wall:north``, ``wall:west``), inner walls as thin boxes centred on their segments
    (``wall:inner<i>``), the layout's static cylinders (``cylinder<i>``), the controlled
    robot (``robot``) and the moving obstacle robots (their scenario names) as cylinder
    bodies.

Driving
    Each robot is a differential drive *driven kinematically*: before every physics step
    its base velocity is set from its wheel speeds — linear ``(vl + vr) / 2`` along the
    heading, yaw rate ``(vr - vl) / wheel_distance`` — and Bullet integrates it while its
    contact solver keeps bodies from passing through each other. The linear velocity is
    aimed along the chord of the step's arc, so without contacts a body ends every
    physics step on the exact differential-drive arc, as in the kinematic world. Gravity
    is off and friction zero; roll, pitch and height are locked (reset whenever a contact
    disturbed them), so a body stays an upright disc sliding on the plane. Wheel speeds
    are clipped as in the kinematic world (the robot to ``robot.max_speed``, an obstacle
    to the larger of its speed and that).

Steps
    ``physics_step`` (default ``control_step / 10``) is rounded so that a whole number of
    physics steps makes one control step. Obstacles choose their command once per control
    step (:func:`bayesarb_kinematic.arena.obstacle_commands`: the rays of the sensing ones in
    one ``rayTestBatch``), the robot's command is held for the step.

Collisions
    After every physics step, a contact point whose normal force is positive (the solver
    had to push: the bodies were driven into each other) or whose distance is negative
    (the shapes overlap) is a collision. The bodies involved stop for the rest of the
    control step — so the robot is stopped *at* the contact, not inside — and the events
    are the kinematic world's: the controlled robot's contacts give
    ``Event("collision", body="robot", other=...)`` (``other`` a wall, a cylinder or
    ``robot:<name>``) and end the episode; an obstacle's contacts with walls, cylinders and
    other obstacles are its own events (and its motion's ``notify_collision``).

Sensors
    Sensors are shared code: they call :meth:`PybulletWorld.ray_distances` (one
    ``rayTestBatch``, the sensor's own body masked out through its collision group) and
    :meth:`PybulletWorld.light_intensity` (the goal light of
    :func:`bayesarb_kinematic.arena.light_intensity`; with ``shadows=True`` a
    ``rayTestBatch`` towards the lamp also lets bodies cast shadows).

What is not a matter of the simulator — the light model, how obstacle motions are built,
bound and told of bumps, wheel-speed limits, the goal and time-out rules — is the
kinematic world's own code (:mod:`bayesarb_kinematic.arena`), so both worlds run the
same rules.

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

from bayesarb.errors import ScenarioError, UnknownNameError
from bayesarb.interfaces import Event, MotorCommand, Observation, Pose, World
from bayesarb.limits import env_switch
from bayesarb.scenario import Layout, Scenario, sample_layout
from bayesarb_kinematic import arena
from bayesarb_kinematic.geometry import cone_distance

from . import GUI_ENV
from ._quiet import quiet_c_output

with quiet_c_output():  # the C library prints its banner at import
    import pybullet as _pb

__all__ = [
    "PybulletWorld",
    "WALL_THICKNESS",
    "INNER_WALL_THICKNESS",
    "RAY_HEIGHT",
    "SOLVER_ITERATIONS",
]

#: thickness (m) of the pen's outer walls; they lie outside the arena, so it changes nothing inside
WALL_THICKNESS = 0.02
#: inner walls are segments in a scenario; here they are boxes this thick (m) centred on
#: the segment, so rays and bodies meet them half of it earlier than the kinematic world's
INNER_WALL_THICKNESS = 0.002
WALL_HEIGHT = 0.06
CYLINDER_HEIGHT = 0.06
ROBOT_HEIGHT = 0.03
ROBOT_MASS = 0.08
#: moving bodies float this far (m) above the plane: no contact with it, nothing to drag
LIFT = 0.001
#: every ray is cast horizontally at this height (m), through the middle of every body
RAY_HEIGHT = LIFT + ROBOT_HEIGHT / 2
#: rays start this far (m) behind their origin, so that an origin on or just inside a
#: surface (a sensor touching a wall) still sees that surface, at distance 0. It is below
#: half the thinnest body, so a ray cannot enter and leave a body within it.
RAY_BACKSTEP = 0.0009
#: fixed constraint-solver iterations per physics step (part of determinism)
SOLVER_ITERATIONS = 10

# Collision groups. Bullet pairs two bodies when each one's group meets the other's mask,
# and a ray (whose own group is bit 0) hits a body when the body's group meets the ray's
# mask and the body's mask has bit 0. Static bodies share bit 1 and leave it out of their
# mask, so walls and cylinders never pair with each other (the pen's corners overlap);
# each moving body has its own bit, so its own rays can leave it out.
_STATIC_GROUP = 2
_STATIC_MASK = 0x7FFFFFFF & ~_STATIC_GROUP
_ALL = 0x7FFFFFFF
_MAX_GROUP_BIT = 30


@dataclass
class _Mover:
    """A driven body: the controlled robot or a moving obstacle."""

    name: str          # "robot" or the obstacle's name
    label: str         # what another body's event calls it: "robot" / "robot:<name>"
    body: int
    group: int         # its collision-group bit (its own rays mask it out)
    radius: float
    cap: float         # wheel-speed limit
    x: float
    y: float
    heading: float
    motion: Any = None
    left: float = 0.0
    right: float = 0.0
    stopped: bool = False


def _want_gui(gui: bool | None) -> bool:
    if gui is None:
        gui = env_switch(GUI_ENV)
    if not gui:
        return False
    if os.name == "posix" and not os.environ.get("DISPLAY") and not os.environ.get("WAYLAND_DISPLAY"):
        warnings.warn("pybullet GUI requested but no display is available; running headless (DIRECT)",
                      RuntimeWarning, stacklevel=4)
        return False
    return True


class PybulletWorld(World):
    """A :class:`~bayesarb.interfaces.World` simulated by pybullet (see the module docstring).

    Args:
        scenario: a validated scenario; every scenario file runs unchanged.
        gui: open the pybullet GUI. ``None`` (default) follows the environment variable
            ``BAYESARB_PYBULLET_GUI=1``; without a display it falls back to headless
            (``DIRECT``) with a warning.
        shadows: let bodies shade the light sensors (a ray towards the lamp); off by
            default, because the kinematic world's light has no shadows.

    Besides the :class:`~bayesarb.interfaces.World` interface it exposes, like the
    kinematic world, ``layout`` (the episode's :class:`~bayesarb.scenario.Layout` from
    :func:`~bayesarb.scenario.sample_layout`, so both worlds show the same layout for a
    seed), ``obstacle_poses``, ``time``, ``robot_radius``, ``body_names``,
    ``segment_names``, ``cylinder_names``, ``body_pose``, ``body_radius`` and
    ``set_robot_pose``; and ``physics_dt``, ``substeps`` and ``client_id``.
    """

    name = "pybullet"

    def __init__(self, scenario: Scenario, gui: bool | None = None, shadows: bool = False,
                 host: Any = None) -> None:
        self.scenario = scenario
        self.dt = float(scenario.control_step)
        physics = scenario.physics_step if scenario.physics_step is not None else self.dt / 10
        if physics > self.dt * (1 + 1e-9):
            raise ScenarioError(f"physics_step {physics} is longer than control_step {self.dt}",
                                file=scenario.source, key_path="physics_step")
        # a whole number of physics steps per control step, so control ticks stay exact
        self.substeps = max(1, int(round(self.dt / physics)))
        self.physics_dt = self.dt / self.substeps
        self.shadows = bool(shadows)
        self.robot_radius = scenario.robot.diameter / 2.0
        self.wheel_distance = float(scenario.robot.wheel_distance)
        self.max_speed = float(scenario.robot.max_speed)
        self.segment_names = ["wall:south", "wall:east", "wall:north", "wall:west"] + [
            f"wall:inner{i}" for i in range(len(scenario.arena.walls))]
        self._client = -1
        self._closed = False
        self.gui = False
        self._motion_items = arena.resolve_motions(scenario, host)
        self._fastest = max([self.max_speed, *(m.speed for m in scenario.moving_obstacles)])
        self._connect(_want_gui(gui))
        self.layout: Layout | None = None
        self.time = 0.0
        self.reset(scenario.seed)

    # -- client ----------------------------------------------------------------------
    def _connect(self, gui: bool) -> None:
        with quiet_c_output():  # DIRECT prints "argv[0]=" on connect
            cid = -1
            if gui:
                cid = _pb.connect(_pb.GUI)
                if cid < 0:
                    warnings.warn("pybullet GUI could not be opened (one per process); running headless (DIRECT)",
                                  RuntimeWarning, stacklevel=4)
            if cid < 0:
                cid = _pb.connect(_pb.DIRECT)
        if cid < 0:
            raise RuntimeError("pybullet: could not connect a physics client")
        self._client = cid
        self.gui = gui and _pb.getConnectionInfo(cid)["connectionMethod"] == _pb.GUI

    @property
    def client_id(self) -> int:
        """This world's pybullet physics client id (``-1`` once closed)."""
        return self._client

    def close(self) -> None:
        """Disconnect the physics client. Safe to call more than once."""
        if getattr(self, "_closed", True):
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

    # -- episode ---------------------------------------------------------------------
    def reset(self, seed: int) -> Observation:
        """New episode: reset the simulation in the same client and rebuild every body."""
        self._check_open()
        s = self.scenario
        c = self._client
        self.layout = sample_layout(s, int(seed))
        _pb.resetSimulation(physicsClientId=c)
        _pb.setGravity(0, 0, 0, physicsClientId=c)
        _pb.setPhysicsEngineParameter(
            fixedTimeStep=self.physics_dt,
            numSubSteps=0,
            numSolverIterations=SOLVER_ITERATIONS,
            deterministicOverlappingPairs=1,
            # a contact must be in the manifold before the step that closes it
            contactBreakingThreshold=max(0.02, 3.0 * self._fastest * self.physics_dt),
            physicsClientId=c,
        )
        if self.gui:
            _pb.configureDebugVisualizer(_pb.COV_ENABLE_RENDERING, 0, physicsClientId=c)
        self._names: dict[int, str] = {}
        self._boxes: dict[int, tuple[float, float, float, float, float]] = {}
        self._cylinder_bodies: list[int] = []
        self._build_static()
        self._build_movers(int(seed))
        if self.gui:
            _pb.configureDebugVisualizer(_pb.COV_ENABLE_RENDERING, 1, physicsClientId=c)
            _pb.resetDebugVisualizerCamera(1.2 * max(s.arena.width, s.arena.height), 0, -89.9,
                                           [s.arena.width / 2, s.arena.height / 2, 0], physicsClientId=c)
        self._steps = 0
        self.time = 0.0
        self._done = False
        return self._observation()

    def _static_body(self, body: int, name: str) -> None:
        c = self._client
        _pb.setCollisionFilterGroupMask(body, -1, _STATIC_GROUP, _STATIC_MASK, physicsClientId=c)
        _pb.changeDynamics(body, -1, lateralFriction=0, spinningFriction=0, rollingFriction=0, restitution=0,
                           physicsClientId=c)
        self._names[body] = name

    def _box(self, name: str, cx: float, cy: float, half_x: float, half_y: float, yaw: float) -> None:
        c = self._client
        half = [half_x, half_y, WALL_HEIGHT / 2]
        shape = _pb.createCollisionShape(_pb.GEOM_BOX, halfExtents=half, physicsClientId=c)
        visual = -1
        if self.gui:
            visual = _pb.createVisualShape(_pb.GEOM_BOX, halfExtents=half, rgbaColor=[0.55, 0.5, 0.45, 1],
                                           physicsClientId=c)
        body = _pb.createMultiBody(0, shape, visual, [cx, cy, WALL_HEIGHT / 2], _yaw_quat(yaw),
                                   useMaximalCoordinates=True, physicsClientId=c)
        self._static_body(body, name)
        self._boxes[body] = (cx, cy, yaw, half_x, half_y)

    def _build_static(self) -> None:
        s = self.scenario
        c = self._client
        assert self.layout is not None
        w, h, t = s.arena.width, s.arena.height, WALL_THICKNESS
        plane = _pb.createCollisionShape(_pb.GEOM_PLANE, physicsClientId=c)
        plane_body = _pb.createMultiBody(0, plane, -1, [0, 0, 0], useMaximalCoordinates=True, physicsClientId=c)
        # the plane is in no collision group: it never enters the broadphase pairs
        _pb.setCollisionFilterGroupMask(plane_body, -1, 0, 0, physicsClientId=c)
        # outer walls: inner faces on the arena's edges, overlapping at the corners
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
            self._cylinder_bodies.append(body)
        self.cylinder_names = [cyl.name for cyl in self.layout.cylinders]
        if self.gui:
            g = s.goal
            lit = _pb.createVisualShape(_pb.GEOM_CYLINDER, radius=g.radius, length=0.002,
                                        rgbaColor=[1, 0.9, 0.2, 0.5], physicsClientId=c)
            _pb.createMultiBody(0, -1, lit, [g.x, g.y, 0.001], physicsClientId=c)

    def _mover(self, name: str, label: str, bit: int, diameter: float, cap: float, pose: Sequence[float],
               rgba: Sequence[float]) -> _Mover:
        c = self._client
        r = diameter / 2
        shape = _pb.createCollisionShape(_pb.GEOM_CYLINDER, radius=r, height=ROBOT_HEIGHT, physicsClientId=c)
        visual = -1
        if self.gui:
            visual = _pb.createVisualShape(_pb.GEOM_CYLINDER, radius=r, length=ROBOT_HEIGHT, rgbaColor=list(rgba),
                                           physicsClientId=c)
        x, y, heading = (float(v) for v in pose)
        body = _pb.createMultiBody(ROBOT_MASS, shape, visual, [x, y, RAY_HEIGHT], _yaw_quat(heading),
                                   useMaximalCoordinates=True, physicsClientId=c)
        group = 1 << bit
        _pb.setCollisionFilterGroupMask(body, -1, group, _ALL, physicsClientId=c)
        _pb.changeDynamics(body, -1, lateralFriction=0, spinningFriction=0, rollingFriction=0, restitution=0,
                           linearDamping=0, angularDamping=0, activationState=_pb.ACTIVATION_STATE_DISABLE_SLEEPING,
                           physicsClientId=c)
        self._names[body] = label
        return _Mover(name, label, body, group, r, cap, x, y, heading)

    def _build_movers(self, seed: int) -> None:
        assert self.layout is not None
        self._robot = self._mover("robot", "robot", 2, self.scenario.robot.diameter, self.max_speed,
                                  self.layout.robot, (0.2, 0.4, 0.9, 1))
        self._obstacles: list[_Mover] = []
        motions = arena.build_motions(self.scenario, self._motion_items, self.layout, seed, self.wheel_distance,
                                      self.dt)
        for k, (start, motion) in enumerate(zip(self.layout.moving, motions)):
            # one collision-group bit per moving body so that its own rays can skip it;
            # past 28 obstacles the last bit is shared (those obstacles' rays skip each other)
            bit = min(3 + k, _MAX_GROUP_BIT)
            mover = self._mover(start.name, f"robot:{start.name}", bit, start.diameter,
                                max(start.speed, self.max_speed), (start.x, start.y, start.heading),
                                (0.85, 0.25, 0.2, 1))
            mover.motion = motion
            self._obstacles.append(mover)
        self._movers = [self._robot, *self._obstacles]
        self._motions = motions
        self._ray_sensing = arena.ray_sensing(motions)
        self._by_body = {m.body: m for m in self._movers}
        self._by_name = {m.name: m for m in self._movers}
        self.body_names = [m.name for m in self._movers]
        # exact shapes by body id, for the ray distances: a disc (x, y, r) or a mover whose
        # centre follows its pose, a rectangle (x, y, cos yaw, sin yaw, half x, half y)
        self._shapes: dict[int, tuple[Any, ...]] = {}
        for cyl, body in zip(self.layout.cylinders, self._cylinder_bodies):
            self._shapes[body] = (cyl.x, cyl.y, cyl.radius)
        for m in self._movers:
            self._shapes[m.body] = (m, None, None)
        for body, (cx, cy, yaw, hx, hy) in self._boxes.items():
            self._shapes[body] = (cx, cy, math.cos(yaw), math.sin(yaw), hx, hy)

    # -- state -----------------------------------------------------------------------
    @property
    def robot_pose(self) -> Pose:
        r = self._robot
        return Pose(r.x, r.y, r.heading)

    @property
    def obstacle_poses(self) -> dict[str, Pose]:
        """The moving obstacles' current poses by name."""
        return {m.name: Pose(m.x, m.y, m.heading) for m in self._obstacles}

    def body_pose(self, name: str) -> Pose:
        """The pose of ``"robot"`` or a moving obstacle by name."""
        m = self._body(name)
        return Pose(m.x, m.y, m.heading)

    def body_radius(self, name: str) -> float:
        return self._body(name).radius

    def _body(self, name: str) -> _Mover:
        try:
            return self._by_name[name]
        except KeyError:
            raise UnknownNameError("body", name, self.body_names) from None

    def set_robot_pose(self, x: float, y: float, heading: float) -> None:
        """Place the controlled robot (tests and analysis scripts); no overlap check."""
        self._check_open()
        r = self._robot
        r.x, r.y, r.heading = float(x), float(y), math.atan2(math.sin(heading), math.cos(heading))
        _pb.resetBasePositionAndOrientation(r.body, (r.x, r.y, RAY_HEIGHT), _yaw_quat(r.heading),
                                            physicsClientId=self._client)
        _pb.resetBaseVelocity(r.body, (0, 0, 0), (0, 0, 0), physicsClientId=self._client)

    def _observation(self) -> Observation:
        return Observation(self.time, self.robot_pose, self.obstacle_poses, done=self._done)

    # -- stepping --------------------------------------------------------------------
    def step(self, command: MotorCommand) -> tuple[Observation, list[Event]]:
        """One control step: obstacles choose their commands, then ``substeps`` physics steps."""
        self._check_open()
        c = self._client
        robot = self._robot
        commands = [command, *arena.obstacle_commands(
            self, self._motions, self._ray_sensing, [Pose(m.x, m.y, m.heading) for m in self._obstacles],
            [m.radius for m in self._obstacles], self.time, self._blind_cast)]
        wheels = [(cmd.left, cmd.right) for cmd in commands]
        for m, (left, right) in zip(self._movers, wheels):
            m.left = arena.clip_wheel(left, m.cap)
            m.right = arena.clip_wheel(right, m.cap)
            m.stopped = False
        contacts: list[tuple[str, str]] = []
        seen: set[tuple[str, str]] = set()
        pdt = self.physics_dt
        wd = self.wheel_distance
        for _ in range(self.substeps):
            for m in self._movers:
                if m.stopped:
                    _pb.resetBaseVelocity(m.body, (0.0, 0.0, 0.0), (0.0, 0.0, 0.0), physicsClientId=c)
                    continue
                v = 0.5 * (m.left + m.right)
                w = (m.right - m.left) / wd
                # Bullet moves a body on a straight line per step; aiming that line along the
                # chord of the wheel-speed arc makes each step end on the exact arc
                half = 0.5 * w * pdt
                chord = v * (math.sin(half) / half) if abs(half) > 1e-12 else v
                a = m.heading + half
                _pb.resetBaseVelocity(m.body, (chord * math.cos(a), chord * math.sin(a), 0.0), (0.0, 0.0, w),
                                      physicsClientId=c)
            _pb.stepSimulation(physicsClientId=c)
            self._after_physics_step(self._touching(), contacts, seen)
        # Bullet's contacts describe the poses *before* its last integration: a body that
        # turned into something in the last physics step would only be seen next time, so
        # the control step's final poses are checked afresh
        _pb.performCollisionDetection(physicsClientId=c)
        self._after_physics_step(self._touching(fresh=True), contacts, seen)
        self._steps += 1
        self.time = self._steps * self.dt
        events: list[Event] = []
        for body, other in contacts:
            m = self._by_name[body]
            events.append(Event("collision", self.time, body=body, other=other, detail={"x": m.x, "y": m.y}))
            if m is not robot:
                arena.notify_bump(m.motion, other)
        if not self._done and any(e.body == "robot" for e in events):
            self._done = True  # the robot touched something (the control loop's rules end the episode)
        return self._observation(), events

    def _after_physics_step(self, touched: dict[int, set[int]], contacts: list[tuple[str, str]],
                            seen: set[tuple[str, str]]) -> None:
        for m in self._movers:
            self._read_pose(m, disturbed=m.body in touched)
        if touched:
            self._depenetrate(touched)
        for a, b in sorted({(min(a, b), max(a, b)) for a, others in touched.items() for b in others}):
            self._contact(a, b, contacts, seen)

    def _touching(self, fresh: bool = False) -> dict[int, set[int]]:
        """Bodies in contact after this physics step: body id -> the ids it touched.

        A contact counts when the solver had to push (normal force > 0: the bodies were
        driven into each other) or the shapes overlap (negative distance); a point merely
        within Bullet's contact margin does not. ``fresh`` (contacts just recomputed, no
        solver since) counts overlaps only.
        """
        touched: dict[int, set[int]] = {}
        for point in _pb.getContactPoints(physicsClientId=self._client):
            if (point[9] > 0.0 and not fresh) or point[8] < 0.0:
                a, b = point[1], point[2]
                touched.setdefault(a, set()).add(b)
                touched.setdefault(b, set()).add(a)
        return touched

    def _read_pose(self, m: _Mover, disturbed: bool) -> None:
        c = self._client
        (x, y, z), (qx, qy, qz, qw) = _pb.getBasePositionAndOrientation(m.body, physicsClientId=c)
        m.x, m.y = x, y
        m.heading = math.atan2(2.0 * (qw * qz + qx * qy), 1.0 - 2.0 * (qy * qy + qz * qz))
        if disturbed or abs(z - RAY_HEIGHT) > 1e-9 or abs(qx) + abs(qy) > 1e-12:
            # a contact tipped, lifted or spun the disc: put it back upright on its plane
            _pb.resetBasePositionAndOrientation(m.body, (x, y, RAY_HEIGHT), _yaw_quat(m.heading), physicsClientId=c)
            _pb.resetBaseVelocity(m.body, (0.0, 0.0, 0.0), (0.0, 0.0, 0.0), physicsClientId=c)

    def _depenetrate(self, touched: dict[int, set[int]]) -> None:
        """Push the movers of this step's contacts back out to the surfaces they touch.

        The solver leaves a body up to about 0.1 mm inside what it hit (more when it turns
        into it). Contacts are recomputed at the new poses; a mover is moved out along the
        contact normal by the depth (half each when two movers meet). Between two discs
        (a robot and a cylinder or another robot) the overlap is solved exactly on their
        circles, since Bullet's cylinder-cylinder distance is only good to about 0.1 mm.
        So a body ends stopped at the contact, as in the kinematic world.
        """
        c = self._client
        _pb.performCollisionDetection(physicsClientId=c)
        pairs = {(min(a, b), max(a, b)) for a, others in touched.items() for b in others}
        deepest: dict[tuple[int, int], tuple[float, tuple[float, float, float]]] = {}
        for point in _pb.getContactPoints(physicsClientId=c):
            a, b, depth = point[1], point[2], point[8]
            if a in self._by_body or b in self._by_body:
                if depth < 0.0:
                    pairs.add((min(a, b), max(a, b)))
                if depth < deepest.get((a, b), (0.0,))[0]:
                    deepest[(a, b)] = (depth, point[7])
        shift: dict[int, list[float]] = {}

        def push(m: _Mover | None, dx: float, dy: float) -> None:
            if m is not None:
                d = shift.setdefault(m.body, [0.0, 0.0])
                d[0] += dx
                d[1] += dy

        for a, b in sorted(pairs):
            ma, mb = self._by_body.get(a), self._by_body.get(b)
            share = 0.5 if (ma is not None and mb is not None) else 1.0
            da, db = self._disc(a), self._disc(b)
            if da is not None and db is not None:
                (ax, ay, ra), (bx, by, rb) = da, db
                dist = math.hypot(ax - bx, ay - by)
                overlap = ra + rb - dist
                if overlap > 0.0 and dist > 0.0:
                    ux, uy = (ax - bx) / dist, (ay - by) / dist
                    push(ma, share * overlap * ux, share * overlap * uy)
                    push(mb, -share * overlap * ux, -share * overlap * uy)
                continue
            for key in ((a, b), (b, a)):
                if key in deepest:
                    depth, n = deepest[key]  # the normal points from key[1] towards key[0]
                    push(self._by_body.get(key[0]), -share * depth * n[0], -share * depth * n[1])
                    push(self._by_body.get(key[1]), share * depth * n[0], share * depth * n[1])
                    break
        for body, (dx, dy) in shift.items():
            m = self._by_body[body]
            m.x += dx
            m.y += dy
            _pb.resetBasePositionAndOrientation(body, (m.x, m.y, RAY_HEIGHT), _yaw_quat(m.heading), physicsClientId=c)

    def _contact(self, a: int, b: int, contacts: list[tuple[str, str]], seen: set[tuple[str, str]]) -> None:
        """Stop the movers of a contact pair and record its events (kinematic naming)."""
        ma, mb = self._by_body.get(a), self._by_body.get(b)
        pairs: list[tuple[str, str]] = []
        if ma is not None and mb is not None:
            if ma is self._robot or mb is self._robot:
                other = mb if ma is self._robot else ma
                pairs.append(("robot", other.label))  # the robot's event only
            else:
                pairs += [(ma.name, mb.label), (mb.name, ma.label)]
        elif ma is not None or mb is not None:
            mover, static = (ma, b) if ma is not None else (mb, a)
            assert mover is not None
            pairs.append((mover.name, self._names.get(static, f"body{static}")))
        for m in (ma, mb):
            if m is not None:
                m.stopped = True
        for pair in pairs:
            if pair not in seen:
                seen.add(pair)
                contacts.append(pair)

    # -- sensing ---------------------------------------------------------------------
    def ray_distances(self, origins: np.ndarray, angles: np.ndarray, max_range: float, exclude: str = "robot",
                      include_robots: bool = True) -> np.ndarray:
        """Distance along each ray to the first wall, cylinder or robot; ``inf`` past ``max_range``.

        One ``rayTestBatch`` at :data:`RAY_HEIGHT`. ``exclude`` names the body carrying the
        sensor (``"robot"`` or an obstacle's name; its collision group is masked out);
        ``include_robots=False`` makes the rays ignore every robot, as for a wanderer that
        senses only walls and cylinders. An origin inside a disc gives distance 0.
        """
        self._check_open()
        origins = np.asarray(origins, dtype=float).reshape(-1, 2)
        angles = np.asarray(angles, dtype=float).reshape(-1)
        n = len(origins)
        mask = _STATIC_GROUP
        if include_robots:
            mask = _ALL
            if exclude:
                mask &= ~self._body(exclude).group
        if n == 0:
            return np.zeros(0)
        ox, oy = origins[:, 0].tolist(), origins[:, 1].tolist()
        cos, sin = np.cos(angles).tolist(), np.sin(angles).tolist()
        out = self._distances(ox, oy, cos, sin, float(max_range), mask, exclude if include_robots else None)
        return np.array([d if d <= max_range else math.inf for d in out])

    def cone_distances(self, origins: np.ndarray, angles: np.ndarray, half_angle: float, max_range: float,
                       exclude: str = "robot") -> np.ndarray:
        """Per cone (apex ``origins[i]``, axis ``angles[i]``, ``±half_angle`` radians): the
        distance to the nearest point inside it of a wall box (its four sides), a cylinder
        or a robot but ``exclude``; ``inf`` past ``max_range``. The exact shapes the rays
        are solved on, with :func:`bayesarb_kinematic.geometry.cone_distance`
        (:class:`~bayesarb.interfaces.ConeSensing`)."""
        self._check_open()
        o = np.asarray(origins, dtype=float).reshape(-1, 2).tolist()
        ang = np.asarray(angles, dtype=float).reshape(-1).tolist()
        if exclude:
            self._body(exclude)
        segs: list[tuple[float, float, float, float]] = []
        for cx, cy, yaw, hx, hy in self._boxes.values():
            c, s = math.cos(yaw), math.sin(yaw)
            corners = [(cx + c * u - s * v, cy + s * u + c * v) for u, v in ((hx, hy), (-hx, hy), (-hx, -hy), (hx, -hy))]
            segs += [(*corners[k], *corners[(k + 1) % 4]) for k in range(4)]
        discs = [(cyl.x, cyl.y, cyl.radius) for cyl in self.layout.cylinders]  # type: ignore[union-attr]
        discs += [(m.x, m.y, m.radius) for m in self._movers if m.name != exclude]
        out = [cone_distance(x, y, a, float(half_angle), segs, discs) for (x, y), a in zip(o, ang)]
        return np.array([d if d <= max_range else math.inf for d in out])

    def _blind_cast(self, xs: list[float], ys: list[float], cosines: list[float], sines: list[float],
                    ranges: list[float]) -> list[float]:
        """The obstacles' own rays in one ``rayTestBatch``: every robot left out, each ray
        cut at its own range (the first hit along a ray does not depend on how far it reaches)."""
        self._check_open()
        out = self._distances(xs, ys, cosines, sines, max(ranges), _STATIC_GROUP, None)
        return [d if d <= r else math.inf for d, r in zip(out, ranges)]

    def _distances(self, ox: list[float], oy: list[float], cos: list[float], sin: list[float], max_range: float,
                   mask: int, exclude: str | None) -> list[float]:
        """:meth:`_cast`, and 0 for an origin inside a cylinder or (unless ``exclude`` is
        ``None``) a robot other than the one it names: Bullet's ray misses a convex shape
        it starts inside; the kinematic world says 0."""
        out = self._cast(ox, oy, cos, sin, max_range, mask, RAY_BACKSTEP)
        discs = [(c.x, c.y, c.radius * c.radius) for c in self.layout.cylinders]  # type: ignore[union-attr]
        if exclude is not None:
            discs += [(m.x, m.y, m.radius * m.radius) for m in self._movers if m.name != exclude]
        for i, (x, y) in enumerate(zip(ox, oy)):
            if any((x - cx) ** 2 + (y - cy) ** 2 <= r2 for cx, cy, r2 in discs):
                out[i] = 0.0
        return out

    def static_ray_distances(self, origins: np.ndarray, angles: np.ndarray, max_range: float) -> np.ndarray:
        """:meth:`ray_distances` against walls and cylinders only (no robot)."""
        return self.ray_distances(origins, angles, max_range, exclude="", include_robots=False)

    def _cast(self, ox: list[float], oy: list[float], cos: list[float], sin: list[float], max_range: float,
              mask: int, backstep: float, depth: int = 0) -> list[float]:
        """One ``rayTestBatch``: the distance from each origin to the body hit (``inf`` = none).

        Bullet's convex ray cast is accurate to about a millimetre on a cylinder and to
        some 1e-5 m on a box (its GJK tolerance): rayTestBatch decides *what* a ray hits,
        the distance is then solved exactly on that body's circle or rectangle at ray
        height. A ray that grazes Bullet's slightly rounder shape but passes the exact one
        (or meets a box only behind its origin) is cast again with that body left out.
        """
        n = len(ox)
        length = max_range + backstep
        starts = [[ox[i] - backstep * cos[i], oy[i] - backstep * sin[i], RAY_HEIGHT] for i in range(n)]
        ends = [[x + length * cos[i], y + length * sin[i], z] for i, (x, y, z) in enumerate(starts)]
        hits = _pb.rayTestBatch(starts, ends, collisionFilterMask=mask, physicsClientId=self._client)
        shapes = self._shapes
        inf = math.inf
        out: list[float] = []
        again: dict[int, list[int]] = {}
        for i, hit in enumerate(hits):
            body = hit[0]
            if body < 0:
                out.append(inf)
                continue
            shape = shapes.get(body)
            d = max(0.0, hit[2] * length - backstep)
            if shape is None:
                out.append(d)
                continue
            x, y, c, s = ox[i], oy[i], cos[i], sin[i]
            if len(shape) == 3:  # a disc: centre, radius (a mover's centre is its current pose)
                cx, cy, r = self._disc(body)  # type: ignore[misc]
                qx, qy = x - cx, y - cy
                b = qx * c + qy * s
                disc = b * b - (qx * qx + qy * qy - r * r)
                if disc >= 0.0:
                    out.append(max(0.0, -b - math.sqrt(disc)))
                    continue
            else:  # a rectangle: centre, cos and sin of its yaw, half extents (slab method)
                cx, cy, cy_, sy_, hx, hy = shape
                px, py = x - cx, y - cy
                near, far = 0.0, inf
                for o, u, h in ((cy_ * px + sy_ * py, cy_ * c + sy_ * s, hx), (-sy_ * px + cy_ * py, -sy_ * c + cy_ * s, hy)):
                    if abs(u) < 1e-15:
                        if abs(o) > h:
                            near, far = inf, -inf
                        continue
                    t1, t2 = (-h - o) / u, (h - o) / u
                    if t1 > t2:
                        t1, t2 = t2, t1
                    near, far = max(near, t1), min(far, t2)
                if near <= far:
                    out.append(near)
                    continue
            out.append(inf)
            again.setdefault(body, []).append(i)
        for body, rays in again.items():
            if depth >= 3:
                continue
            group, body_mask = self._filter_of(body)
            _pb.setCollisionFilterGroupMask(body, -1, 0, body_mask, physicsClientId=self._client)
            try:
                rest = self._cast([ox[i] for i in rays], [oy[i] for i in rays], [cos[i] for i in rays],
                                  [sin[i] for i in rays], max_range, mask, backstep, depth + 1)
            finally:
                _pb.setCollisionFilterGroupMask(body, -1, group, body_mask, physicsClientId=self._client)
            for i, d in zip(rays, rest):
                out[i] = d
        return out

    def _disc(self, body: int) -> tuple[float, float, float] | None:
        """A disc body's current centre and radius (``None`` for a box or the plane)."""
        shape = self._shapes.get(body)
        if shape is None or len(shape) != 3:
            return None
        if isinstance(shape[0], _Mover):
            return shape[0].x, shape[0].y, shape[0].radius
        return shape

    def _filter_of(self, body: int) -> tuple[int, int]:
        """A body's collision group and mask."""
        mover = self._by_body.get(body)
        return (mover.group, _ALL) if mover is not None else (_STATIC_GROUP, _STATIC_MASK)

    def light_intensity(self, points: np.ndarray, angles: np.ndarray) -> np.ndarray:
        """Light in ``[0, 1]`` from the goal light at ``points (n, 2)`` for sensors facing ``angles``.

        The kinematic world's model (:func:`bayesarb_kinematic.arena.light_intensity`); with ``shadows=True`` a point
        whose ray towards the lamp (``goal.light_height`` above the goal) hits a body is dark.
        """
        self._check_open()
        pts = np.asarray(points, dtype=float).reshape(-1, 2)
        ang = np.asarray(angles, dtype=float).reshape(-1)
        out = arena.light_intensity(self.scenario.goal, pts, ang)
        if self.shadows and len(pts):
            g = self.scenario.goal
            start = np.column_stack([pts, np.full(len(pts), RAY_HEIGHT)])
            lamp = [[g.x, g.y, RAY_HEIGHT + g.light_height]] * len(pts)
            mask = _ALL & ~self._robot.group  # the sensors sit on the robot's rim
            hits = _pb.rayTestBatch(start.tolist(), lamp, collisionFilterMask=mask, physicsClientId=self._client)
            out = np.where([h[0] >= 0 for h in hits], 0.0, out)
        return out


def _yaw_quat(heading: float) -> tuple[float, float, float, float]:
    return (0.0, 0.0, math.sin(heading / 2), math.cos(heading / 2))
