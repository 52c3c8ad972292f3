"""The four interfaces plugins fill (World, Sensor, InferenceEngine, BehaviorNetwork),
and the two plain registered items (Behavior, Perception) plus obstacle Motions.

Every subclass must set the class attributes listed under *Attributes*; every
abstract method raises ``NotImplementedError`` when called on the base class.
Units: metres, seconds, radians; wheel speeds in m/s.
"""

from __future__ import annotations

from abc import ABC, abstractmethod
from collections.abc import Collection, Mapping, Sequence
from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Any, ClassVar, Protocol, runtime_checkable

import numpy as np

if TYPE_CHECKING:  # pragma: no cover - typing only
    from .bayesnet import BayesianNetwork, Evidence, EvidenceBatch
    from .behaviornet import BehaviorNetworkSpec

__all__ = [
    "NO_BEHAVIOR",
    "Pose",
    "MotorCommand",
    "Event",
    "Observation",
    "Percept",
    "TickRecord",
    "World",
    "Sensor",
    "InferenceEngine",
    "BehaviorNetwork",
    "Behavior",
    "Perception",
    "Motion",
    "RobotBody",
    "RobotBlindRays",
    "ConeSensing",
    "LightField",
    "BindableMotion",
    "CollisionAwareMotion",
    "RaySensingMotion",
    "ArenaCheckedMotion",
    "missing_capabilities",
    "KnowsLayout",
]


#: what a perception reports as the previous behavior before anything has been selected
NO_BEHAVIOR = "none"


@dataclass(frozen=True)
class Pose:
    """A planar pose: position in metres, heading in radians (0 = +x, counter-clockwise)."""

    x: float
    y: float
    heading: float

    def as_array(self) -> np.ndarray:
        return np.array([self.x, self.y, self.heading], dtype=float)


@dataclass(frozen=True)
class MotorCommand:
    """Wheel speeds of a differential drive in m/s (positive = forward)."""

    left: float
    right: float


@dataclass(frozen=True)
class Event:
    """Something that happened during a world step.

    ``kind`` is ``"collision"``, ``"goal"`` or ``"timeout"``; for a collision ``other``
    names what was hit (``"wall:north"``, ``"cylinder:2"``, ``"robot:obstacle1"``) and
    ``body`` names which body hit it (``"robot"`` for the controlled robot).
    """

    kind: str
    time: float
    body: str = "robot"
    other: str = ""
    detail: Mapping[str, Any] = field(default_factory=dict)


@dataclass(frozen=True)
class Observation:
    """What a world returns after ``reset`` and ``step``: time and the bodies' poses.

    Sensor readings are not part of it: sensors query the world themselves
    (:meth:`World.ray_distances`, :meth:`World.light_intensity`).
    """

    time: float
    robot: Pose
    obstacles: Mapping[str, Pose] = field(default_factory=dict)
    done: bool = False


@dataclass(frozen=True)
class Percept:
    """A perception's output for one tick.

    ``propositions`` are the true propositions for the behavior network; ``evidence``
    is hard and soft evidence for the Bayesian network; ``estimates`` are what the
    perception estimated beyond them, by name, for the behaviors that read the percept
    (:attr:`Behavior.receives_percept`; empty by default).
    """

    propositions: frozenset[str]
    evidence: "Evidence"
    estimates: Mapping[str, Any] = field(default_factory=dict)


@dataclass
class TickRecord:
    """The explanation record of one behavior-network tick.

    ``components[module]`` maps each activation component (``state``, ``goals``,
    ``protected``, ``backward``, ``forward``, ``conflictor``, ``decay_factor``, ``bias``
    and so on) to its value at this tick.
    """

    tick: int
    activation: dict[str, float]
    components: dict[str, dict[str, float]]
    executable: dict[str, bool]
    theta: float
    selected: str | None

    def to_json(self) -> dict[str, Any]:
        return {
            "tick": self.tick,
            "activation": dict(self.activation),
            "components": {m: dict(c) for m, c in self.components.items()},
            "executable": dict(self.executable),
            "theta": self.theta,
            "selected": self.selected,
        }


class World(ABC):
    """A simulated world: owns time and bodies.

    Attributes:
        name: the registered name (``"kinematic"``, ``"pybullet"``).
        dt: the control step in seconds.

    A world is built from a validated scenario (``factory(scenario)``), ``reset(seed)``
    places every body (random parts drawn from ``seed``) and ``step(command)`` advances
    one control step. Same seed and same commands give the same observations and events.
    """

    name: ClassVar[str] = ""
    dt: float = 0.1

    @abstractmethod
    def reset(self, seed: int) -> Observation:
        """Start a new episode from ``seed`` and return the first observation."""
        raise NotImplementedError

    @abstractmethod
    def step(self, command: MotorCommand) -> tuple[Observation, list[Event]]:
        """Apply ``command`` to the controlled robot for one control step.

        Returns the new observation and the events of this step (collisions, the goal
        reached, a time-out). After a collision the robot does not end inside the body
        it hit.
        """
        raise NotImplementedError

    @abstractmethod
    def ray_distances(
        self, origins: np.ndarray, angles: np.ndarray, max_range: float, exclude: str = "robot"
    ) -> np.ndarray:
        """Distance along each ray to the first body hit, ``inf`` if none within ``max_range``.

        ``origins`` is ``(n, 2)`` in world coordinates, ``angles`` ``(n,)`` world angles.
        ``exclude`` names a body the rays ignore (the one carrying the sensor).
        """
        raise NotImplementedError

    @abstractmethod
    def light_intensity(self, points: np.ndarray, angles: np.ndarray) -> np.ndarray:
        """Light (0..1) arriving at each point from the goal light, for a sensor facing ``angles``."""
        raise NotImplementedError

    @property
    @abstractmethod
    def robot_pose(self) -> Pose:
        """The controlled robot's current pose."""
        raise NotImplementedError

    def close(self) -> None:
        """Release resources (a physics client). Called once; safe to call twice."""


class Sensor(ABC):
    """Turns world state into readings, with its noise model.

    Attributes:
        name: registered name (``"ir"``, ``"light"``).
        size: the number of values per reading.
        full_scale: the largest noiseless value (noise is a fraction of it).
        directions_deg: optional, where each value's sensor points, degrees from the
            heading (counter-clockwise positive), one per value; ``bayesarb replay``
            draws them as rays from the body's edge. ``None``: not declared.
        range_m: optional, how far a ranging sensor sees (metres), the drawn ray length.
        requires: the capabilities (Protocols below, e.g. :class:`LightField`) a world
            must have for this sensor; see :func:`missing_capabilities`.
    """

    name: ClassVar[str] = ""
    size: int = 0
    full_scale: float = 1.0
    directions_deg: tuple[float, ...] | None = None
    range_m: float | None = None
    requires: tuple[type, ...] = ()  # a class's, or an instance's own (the ir sensor's cone)

    @abstractmethod
    def read(self, world: World, rng: np.random.Generator) -> np.ndarray:
        """Return a reading of shape ``(size,)``, values in ``[0, full_scale]``."""
        raise NotImplementedError


class InferenceEngine(ABC):
    """Answers posterior marginals of a discrete Bayesian network.

    Attributes:
        name: registered name (``"exact"``, ``"pomegranate"``).
        exact: whether answers are exact; an approximate engine (loopy belief
            propagation) must set ``False``.
        temporal: whether the engine filters temporal (two-slice) networks
            (:mod:`bayesarb.temporal`): then ``posteriors`` is one tick and ``reset``
            starts an episode. An engine that does not must refuse such a model.

    Built as ``factory(model, **options)``; the model is fixed for the engine's life.
    """

    name: ClassVar[str] = ""
    exact: ClassVar[bool] = True
    temporal: ClassVar[bool] = False

    def __init__(self, model: "BayesianNetwork", **options: Any) -> None:
        temporal = getattr(model, "temporal", None)
        if temporal is not None and not type(self).temporal:
            from .errors import ModelError

            raise ModelError(
                f"network '{model.name}' is temporal (it carries {', '.join(temporal.carried)} from tick to "
                f"tick) and engine '{self.name or type(self).__name__}' does not filter temporal networks: "
                "use the exact engine", file=model.source)
        self.model = model
        self.options = options

    def reset(self) -> None:
        """Start an episode (called by the control loop before its first tick): a
        temporal engine forgets the past; a static one has nothing to do."""

    @abstractmethod
    def posteriors(self, evidence: "Evidence | None" = None) -> dict[str, np.ndarray]:
        """Posterior marginal of every node (a 1-d array over its states).

        Nodes with hard evidence get the one-hot vector of their observed state.
        Raises :class:`~bayesarb.errors.ImpossibleEvidenceError` when the evidence has
        probability zero, :class:`~bayesarb.errors.EvidenceError` when it names an
        unknown node or state.
        """
        raise NotImplementedError

    def marginals(self, evidence: "Evidence | None", nodes: Sequence[str]) -> dict[str, np.ndarray]:
        """The posterior marginals of ``nodes`` only (``node -> 1-d array``), the same
        values :meth:`posteriors` gives for them: for a caller that reads a few nodes
        each query (the control loop's β). The default narrows :meth:`posteriors`; an
        engine that can skip handing out the rest overrides it."""
        post = self.posteriors(evidence)
        for name in nodes:
            if name not in post:
                from .errors import UnknownNameError

                raise UnknownNameError("node", str(name), post)
        return {name: post[name] for name in nodes}

    def posteriors_batch(self, batch: "EvidenceBatch") -> dict[str, np.ndarray]:
        """Posteriors for many evidence rows: ``node -> (n_rows, n_states)``.

        The default loops over rows; engines override it with a vectorized path.
        """
        rows = [self.posteriors(ev) for ev in batch.rows()]
        return {name: np.stack([r[name] for r in rows]) for name in self.model.node_names}

    @property
    def metadata(self) -> dict[str, Any]:
        return {"name": self.name, "exact": self.exact, **self.options}


class BehaviorNetwork(ABC):
    """An activation-spreading arbiter over competence modules.

    Attributes:
        name: registered dynamics name (``"maes"``, ``"min-cho"``).

    Built as ``factory(spec)`` from a loaded behavior network. Each ``step`` takes the
    true propositions and a bias per module (β) and selects at most one executable
    module.
    """

    name: ClassVar[str] = ""

    def __init__(self, spec: "BehaviorNetworkSpec") -> None:
        self.spec = spec

    @property
    def module_names(self) -> list[str]:
        return [m.name for m in self.spec.modules]

    @abstractmethod
    def reset(self) -> None:
        """Activations to 0, θ to its initial value, tick counter to 0."""
        raise NotImplementedError

    @abstractmethod
    def step(
        self, state: Collection[str], bias: Mapping[str, float] | None = None
    ) -> TickRecord:
        """One tick: spread activation from ``state`` (true propositions) and ``bias``
        (β per module name, missing = 0), select, and return the tick's record."""
        raise NotImplementedError


class Behavior(ABC):
    """A registered behavior: the motor command a competence module issues.

    Attributes:
        name: registered name (``"go_straight"``).
        preconditions, add, delete: optional defaults for a module that runs it.
        sensors: the sensor names it reads (class or instance attribute, default none
            beyond what the perception reads): a run whose perception and ``sensors:``
            block lack one is refused when it is built, naming the behavior's parameters.
        receives_percept: ``True`` for a behavior that acts on the perception's
            estimates: the control loop then calls ``command(readings, max_speed,
            percept=...)`` with the tick's :class:`Percept`.

    Lifecycle (the control loop calls these; the defaults do nothing): ``reset()`` at the
    start of every episode, before the first tick; ``on_selected()`` when the module
    running this behavior starts running (it was not running the tick before);
    ``on_deselected()`` when another module takes over. Both come before that tick's
    ``command``. While the network selects nothing (θ is being lowered) the running
    behavior keeps running and gets no call. A timed behavior ("stand still for N
    ticks") starts its count in ``on_selected`` and counts down in ``command``.
    """

    name: ClassVar[str] = ""
    preconditions: ClassVar[Sequence[str]] = ()
    add: ClassVar[Sequence[str]] = ()
    delete: ClassVar[Sequence[str]] = ()
    sensors: Sequence[str] = ()
    receives_percept: ClassVar[bool] = False

    def reset(self) -> None:
        """A new episode starts: forget any state kept from the last one."""

    def on_selected(self) -> None:
        """The module running this behavior starts running."""

    def on_deselected(self) -> None:
        """Another module takes over from the one running this behavior."""

    @abstractmethod
    def command(self, readings: Mapping[str, np.ndarray], max_speed: float) -> MotorCommand:
        """The wheel speeds to issue, given the current sensor readings."""
        raise NotImplementedError


class Perception(ABC):
    """Maps sensor readings (with their short history) to propositions and evidence.

    Attributes:
        name: registered name.
        sensors: the sensor names it reads.
        propositions: every proposition it can make true, or ``None`` (undeclared).
            Declared, a module precondition outside it is an error when a run is built.
        evidence_nodes: evidence node name -> its states in order, or ``None``. A
            Bayesian network node of the same name must list the same states in the same
            order (except ``previous_behavior_node``).
        previous_behavior_node: the evidence node that receives the previous behavior as
            hard evidence (``"previous_behavior"``), or ``None`` if it reports none.
        reported_behaviors: the behaviors it can report on that node (anything else
            would be reported as :data:`NO_BEHAVIOR`). When the Bayesian network has the
            node, every behavior a module runs must be reported and be a state of the
            node: a mismatch is an error when the run is built, never a silent ``none``.
        receives_command: ``True`` for a perception that wants the robot's own motion:
            the control loop then calls ``perceive(readings, previous_behavior,
            command=...)`` with the motor command sent the tick before (standing still,
            ``MotorCommand(0, 0)``, at an episode's first tick).
    """

    name: ClassVar[str] = ""
    sensors: ClassVar[Sequence[str]] = ()
    receives_command: ClassVar[bool] = False
    propositions: Sequence[str] | None = None
    evidence_nodes: Mapping[str, Sequence[str]] | None = None
    previous_behavior_node: str | None = None
    reported_behaviors: Sequence[str] | None = None

    def reset(self) -> None:
        """Forget the history (a new episode)."""

    @abstractmethod
    def perceive(
        self, readings: Mapping[str, np.ndarray], previous_behavior: str | None
    ) -> Percept:
        """Propositions for the behavior network and evidence for the Bayesian network."""
        raise NotImplementedError


class Motion(ABC):
    """How a moving obstacle drives: a wanderer or a scripted path.

    Built as ``factory(**params)``; ``command`` is called each control step with the
    obstacle's pose, the world (for rays that ignore robots, if it senses) and time.
    """

    name: ClassVar[str] = ""

    def reset(self, rng: np.random.Generator) -> None:
        """A new episode; ``rng`` is this obstacle's own seeded generator."""

    @abstractmethod
    def command(self, pose: Pose, world: World, time: float) -> MotorCommand:
        raise NotImplementedError


# -- capabilities ----------------------------------------------------------------------
# What only some worlds offer, or only some motions want, is a Protocol: a world or a
# motion has the capability when it has the members (``isinstance(world, RobotBlindRays)``).
# Check once, when the parts are put together, not on every tick (an ``isinstance``
# against a Protocol costs microseconds).


@runtime_checkable
class RobotBody(Protocol):
    """A world that tells the controlled robot's radius (m): where a kit's sensors sit."""

    robot_radius: float


@runtime_checkable
class KnowsLayout(Protocol):
    """A world that keeps the layout it reset to (``sample_layout(scenario, seed)``), so
    the control loop need not sample it again."""

    layout: Any


@runtime_checkable
class RobotBlindRays(Protocol):
    """A world whose rays can leave every robot out: they see walls and static obstacles
    only (a wanderer that cannot see robots, as in the paper's experiment)."""

    def static_ray_distances(self, origins: np.ndarray, angles: np.ndarray, max_range: float) -> np.ndarray:
        """:meth:`World.ray_distances` against walls and static obstacles only."""
        ...


@runtime_checkable
class ConeSensing(Protocol):
    """A world that answers cone queries exactly: per cone (apex, axis angle, half-angle),
    the distance to the nearest point of any body inside it but ``exclude`` (``inf`` past
    ``max_range``). A cone-shaped proximity sensor reads this; rays can pass between a
    wall's end and a thin wall met at a shallow angle, a cone cannot."""

    def cone_distances(self, origins: np.ndarray, angles: np.ndarray, half_angle: float, max_range: float,
                       exclude: str = "robot") -> np.ndarray:
        ...


@runtime_checkable
class LightField(Protocol):
    """A world with a goal light: what a light sensor at ``points`` facing ``angles`` receives."""

    def light_intensity(self, points: np.ndarray, angles: np.ndarray) -> np.ndarray:
        ...


@runtime_checkable
class BindableMotion(Protocol):
    """A motion that wants to know the body it drives before ``reset`` (its name, radius,
    wheel distance and the control step)."""

    def bind(self, name: str, radius: float, wheel_distance: float, dt: float) -> None:
        ...


@runtime_checkable
class CollisionAwareMotion(Protocol):
    """A motion that is told when its body bumped into ``other`` (to turn away)."""

    def notify_collision(self, other: str) -> None:
        ...


@runtime_checkable
class ArenaCheckedMotion(Protocol):
    """A motion whose parameters name places (a scripted path's points), checked against
    the scenario's arena when the scenario is loaded."""

    def arena_problem(self, width: float, height: float) -> tuple[str, str] | None:
        """``(key path under the motion's params, what is wrong)`` for the first place
        outside the ``width`` × ``height`` arena, or ``None``."""
        ...


@runtime_checkable
class RaySensingMotion(Protocol):
    """A motion that senses through rays from its body's rim (blind to robots where the
    world allows) and says which before it chooses its command, so that a world can cast
    every obstacle's rays in one query. ``command(pose, world, time)`` must give the
    same as ``command_from_rays(pose, <those rays' distances>, time)``."""

    def rim_rays(self, pose: Pose) -> tuple[np.ndarray, float] | None:
        """The rays to cast this step: their angles from the heading and their range
        (m); ``None`` for none."""
        ...

    def command_from_rays(self, pose: Pose, distances: Sequence[float] | None, time: float) -> MotorCommand:
        """The command, given the distances (m, ``inf`` for nothing within range) along
        :meth:`rim_rays`, in their order (``None`` when it asked for none)."""
        ...


def missing_capabilities(world: object, required: Sequence[type]) -> list[str]:
    """The names of the capabilities in ``required`` that ``world`` lacks (``[]``: none)."""
    return [cap.__name__ for cap in required if not isinstance(world, cap)]
