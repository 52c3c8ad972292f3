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
from typing import TYPE_CHECKING, Any, ClassVar

import numpy as np

if TYPE_CHECKING:  # pragma: no cover - typing only
    from .bayesnet import BayesianNetwork, Evidence, EvidenceBatch
    from .behaviornet import BehaviorNetworkSpec

__all__ = [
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
]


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
    is hard and soft evidence for the Bayesian network.
    """

    propositions: frozenset[str]
    evidence: "Evidence"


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
    """

    name: ClassVar[str] = ""
    size: int = 0
    full_scale: float = 1.0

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

    Built as ``factory(model, **options)``; the model is fixed for the engine's life.
    """

    name: ClassVar[str] = ""
    exact: ClassVar[bool] = True

    def __init__(self, model: "BayesianNetwork", **options: Any) -> None:
        self.model = model
        self.options = options

    @abstractmethod
    def posteriors(self, evidence: "Evidence | None" = None) -> dict[str, np.ndarray]:
        """Posterior marginal of every node (a 1-d array over its states).

        Nodes with hard evidence get the one-hot vector of their observed state.
        Raises :class:`~bayesarb.errors.ImpossibleEvidenceError` when the evidence has
        probability zero, :class:`~bayesarb.errors.EvidenceError` when it names an
        unknown node or state.
        """
        raise NotImplementedError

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
    """

    name: ClassVar[str] = ""
    preconditions: ClassVar[Sequence[str]] = ()
    add: ClassVar[Sequence[str]] = ()
    delete: ClassVar[Sequence[str]] = ()

    @abstractmethod
    def command(self, readings: Mapping[str, np.ndarray], max_speed: float) -> MotorCommand:
        """The wheel speeds to issue, given the current sensor readings."""
        raise NotImplementedError


class Perception(ABC):
    """Maps sensor readings (with their short history) to propositions and evidence.

    Attributes:
        name: registered name.
        sensors: the sensor names it reads.
        propositions: every proposition it can make true (empty = not declared); a
            behavior network precondition outside it is an error when a run is built.
        evidence_nodes: node name -> the states, in order, of the evidence it gives
            (empty = not declared); a Bayesian network node of that name must list
            exactly those states in that order.
    """

    name: ClassVar[str] = ""
    sensors: ClassVar[Sequence[str]] = ()
    propositions: ClassVar[Sequence[str]] = ()
    evidence_nodes: ClassVar[Mapping[str, Sequence[str]]] = {}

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
