"""bayesarb: probabilistic behavior arbitration.

A Maes-style behavior network selects what a robot does next; a Bayesian network that
infers the situation adds a bias β to that choice (Min & Cho). Everything concrete —
worlds, sensors, inference engines, dynamics, behaviors, perceptions — is a plugin.
"""

from __future__ import annotations

from .errors import (
    BayesarbError,
    EvidenceError,
    ExpectationFailed,
    ImpossibleEvidenceError,
    InputError,
    ModelError,
    PluginError,
    ScenarioError,
    UnknownNameError,
)
from .hookspecs import hookimpl
from .interfaces import (
    Behavior,
    BehaviorNetwork,
    Event,
    InferenceEngine,
    Motion,
    MotorCommand,
    Observation,
    Percept,
    Perception,
    Pose,
    Sensor,
    TickRecord,
    World,
)

__version__ = "0.1.0"

__all__ = [
    "__version__",
    "hookimpl",
    "BayesarbError",
    "InputError",
    "ModelError",
    "ScenarioError",
    "EvidenceError",
    "ImpossibleEvidenceError",
    "PluginError",
    "UnknownNameError",
    "ExpectationFailed",
    "World",
    "Sensor",
    "InferenceEngine",
    "BehaviorNetwork",
    "Behavior",
    "Perception",
    "Motion",
    "Pose",
    "MotorCommand",
    "Event",
    "Observation",
    "Percept",
    "TickRecord",
]
