"""Behavior networks: competence modules, goals and parameters (DESIGN §4), their YAML
loader with validation, and the link structure of the paper's Table 1.

File format (see ``docs/behavior-network.md``)::

    name: khepera
    parameters: {phi: 20, gamma: 70, delta: 50, pi: 20, theta: 45, xi: 30}
    goals: {reach_goal: 1.0, avoid_obstacle: 1.0}     # proposition: strength >= 0
    protected_goals: []
    modules:
      - name: turn_right
        behavior: turn_right        # a registered behavior; defaults to the module name
        preconditions: [near_obstacle, shade_area]
        add: [avoid_obstacle]
        delete: [nothing]

A file may start from another with ``extends: PATH_OR_PACKAGE:NAME`` (for example
``extends: bayesarb:paper_bn``) and add or replace modules, goals and parameters
(:mod:`bayesarb.extends`).

The dynamics (how activation spreads) live in dynamics plugins (``maes``, ``min-cho``);
this module only describes the network and its links.
"""

from __future__ import annotations

import dataclasses
import math
import os
import warnings
from collections.abc import Collection, Iterable, Iterator, Mapping
from dataclasses import dataclass, field
from functools import cached_property
from pathlib import Path
from typing import Any

import networkx as nx

from .errors import ModelError, UnknownNameError, did_you_mean, name_problem
from .extends import BEHAVIORNET_EXTEND_KEYS, EXTENDS_KEY, extend_behaviornet_doc
from .fileio import load_yaml
from .kinds import KIND_BEHAVIORNET, refuse_other_kind
from .resources import resolve_model_path

__all__ = [
    "CompetenceModule",
    "Parameters",
    "BehaviorNetworkSpec",
    "LinkGraph",
    "LINK_KINDS",
    "load_behavior_network",
    "behavior_network_from_dict",
    "BehaviorNetworkWarning",
    "UnachievableGoalWarning",
    "IdleProtectedGoalWarning",
    "PARAMETER_SCALE",
    "UnknownNameInNetworkError",
]

#: The internal link kinds of the paper's Table 1.
LINK_KINDS: tuple[str, ...] = ("predecessor", "successor", "conflictor")

_TOP_KEYS = ("name", "description", "parameters", "goals", "protected_goals", "modules")
_MODULE_KEYS = ("name", "behavior", "preconditions", "add", "delete", "description")
# Names appear on the command line as ``--state P,Q`` and ``--bias MODULE=x``.
_FORBIDDEN_CHARS = (",", "=")


class UnknownNameInNetworkError(UnknownNameError, ModelError):
    """An unknown name (behavior, parameter) in a behavior network file: both an
    :class:`~bayesarb.errors.UnknownNameError` (with "did you mean") and a
    :class:`~bayesarb.errors.ModelError`."""


class BehaviorNetworkWarning(UserWarning):
    """A behavior network that is valid but does something its author likely did not
    mean; each is also kept in ``spec.warnings``, and the commands print them one a line."""


class UnachievableGoalWarning(BehaviorNetworkWarning):
    """A goal proposition that no module's add list contains: it can never spread."""


class IdleProtectedGoalWarning(BehaviorNetworkWarning):
    """A protected goal that no module's delete list contains: it takes no activation."""


@dataclass(frozen=True)
class CompetenceModule:
    """A competence module: the behavior it runs, its preconditions, add and delete lists."""

    name: str
    behavior: str
    preconditions: tuple[str, ...] = ()
    add: tuple[str, ...] = ()
    delete: tuple[str, ...] = ()

    def executable(self, state: Collection[str]) -> bool:
        """True when every precondition is in ``state`` (the true propositions)."""
        return all(p in state for p in self.preconditions)


@dataclass(frozen=True)
class Parameters:
    """The global parameters of Maes's network and the paper's bias weight.

    ``phi`` weighs state input and successor links, ``gamma`` goal input and predecessor
    links, ``delta`` protected goals and conflictor links, ``pi`` is the mean activation,
    ``theta`` the initial threshold, ``xi`` the Bayesian bias. Defaults are the values
    of DESIGN §4's example file.
    """

    phi: float = 20.0
    gamma: float = 70.0
    delta: float = 50.0
    pi: float = 20.0
    theta: float = 45.0
    xi: float = 30.0

    #: parameters that must be strictly positive (γ divides, π and θ scale selection).
    POSITIVE = ("gamma", "pi", "theta")

    def __post_init__(self) -> None:
        for f in dataclasses.fields(self):
            value = getattr(self, f.name)
            problem = _parameter_problem(f.name, value)
            if problem:
                raise ModelError(problem, key_path=["parameters", f.name])
            object.__setattr__(self, f.name, float(value))

    def to_dict(self) -> dict[str, float]:
        return {f.name: getattr(self, f.name) for f in dataclasses.fields(self)}


#: the largest parameter, goal strength or bias, and the inverse of the smallest γ, π and θ:
#: an activation sums products and ratios of them (γ·g, φ/γ, δ/γ), which must stay finite
#: (a φ of 1e308 or a γ of 1e-308 made every activation NaN)
PARAMETER_SCALE = 1e6


def _parameter_problem(name: str, value: Any) -> str:
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        return f"must be a number, got {value!r}"
    if not math.isfinite(value):
        return f"must be finite, got {value!r}"
    if name in Parameters.POSITIVE:
        if value <= 0:
            return f"must be > 0, got {value!r}"
        if value < 1 / PARAMETER_SCALE:
            return f"must be at least {1 / PARAMETER_SCALE:g}, got {value!r}"
    elif value < 0:
        return f"must be >= 0, got {value!r}"
    if value > PARAMETER_SCALE:
        return f"must be at most {PARAMETER_SCALE:g}, got {value!r}"
    return ""


_PARAM_NAMES = tuple(f.name for f in dataclasses.fields(Parameters))


class LinkGraph(nx.MultiDiGraph):
    """The internal links between modules (the paper's Table 1) as a multigraph.

    Nodes are module names (attribute ``behavior``). Every edge ``x -> y`` has the
    attributes ``kind`` (``predecessor``, ``successor`` or ``conflictor``) and
    ``proposition``; its key is ``(kind, proposition)``. Edges point the way activation
    moves:

    - predecessor ``x -> y``: ``j`` in x's preconditions and y's add list (x, not
      executable, spreads backward to y while ``j`` is false);
    - successor ``x -> y``: ``j`` in x's add list and y's preconditions (x, executable,
      spreads forward to y while ``j`` is false);
    - conflictor ``x -> y``: ``j`` in x's preconditions and y's delete list (x takes
      activation away from y while ``j`` is true).

    The structure does not depend on the state: whether a link is active at a tick
    (``j`` true or false, x executable) is decided by the dynamics. A module is never
    linked to itself (a module that deletes its own precondition does not inhibit
    itself). External links (sensors, goals, protected goals) are kept as lists.
    """

    @classmethod
    def from_modules(
        cls,
        modules: Iterable[CompetenceModule],
        goals: Iterable[str] = (),
        protected_goals: Iterable[str] = (),
    ) -> "LinkGraph":
        modules = list(modules)
        graph = cls()
        for m in modules:
            graph.add_node(m.name, behavior=m.behavior)
        by_pre: dict[str, list[str]] = {}
        by_add: dict[str, list[str]] = {}
        by_del: dict[str, list[str]] = {}
        for m in modules:
            for j in m.preconditions:
                by_pre.setdefault(j, []).append(m.name)
            for j in m.add:
                by_add.setdefault(j, []).append(m.name)
            for j in m.delete:
                by_del.setdefault(j, []).append(m.name)
        for j, pre in by_pre.items():
            for x in pre:
                for y in by_add.get(j, ()):
                    if x != y:
                        graph.add_edge(x, y, key=("predecessor", j), kind="predecessor", proposition=j)
                        graph.add_edge(y, x, key=("successor", j), kind="successor", proposition=j)
                for y in by_del.get(j, ()):
                    if x != y:
                        graph.add_edge(x, y, key=("conflictor", j), kind="conflictor", proposition=j)
        goal_set, protected_set = set(goals), set(protected_goals)
        graph.graph["sensor_links"] = tuple((j, m.name) for m in modules for j in m.preconditions)
        graph.graph["goal_links"] = tuple((m.name, j) for m in modules for j in m.add if j in goal_set)
        graph.graph["protected_links"] = tuple(
            (m.name, j) for m in modules for j in m.delete if j in protected_set
        )
        return graph

    def links(self, kind: str) -> list[tuple[str, str, str]]:
        """Every ``(source, target, proposition)`` link of one kind, in a stable order."""
        if kind not in LINK_KINDS:
            raise UnknownNameError("link kind", kind, LINK_KINDS)
        return sorted((u, v, d["proposition"]) for u, v, d in self.edges(data=True) if d["kind"] == kind)

    def active_links(self, state: Collection[str], executable: Collection[str]) -> Iterator[tuple[str, str, str, str]]:
        """``(kind, source, target, proposition)`` of the links that carry activation
        when ``state`` is true and the modules in ``executable`` can run (Table 1)."""
        for u, v, d in self.edges(data=True):
            j, kind = d["proposition"], d["kind"]
            if kind == "predecessor" and j not in state and u not in executable:
                yield kind, u, v, j
            elif kind == "successor" and j not in state and u in executable:
                yield kind, u, v, j
            elif kind == "conflictor" and j in state:
                yield kind, u, v, j

    @property
    def sensor_links(self) -> tuple[tuple[str, str], ...]:
        """``(proposition, module)``: a proposition in a module's preconditions."""
        return self.graph.get("sensor_links", ())

    @property
    def goal_links(self) -> tuple[tuple[str, str], ...]:
        """``(module, goal)``: a goal in a module's add list."""
        return self.graph.get("goal_links", ())

    @property
    def protected_links(self) -> tuple[tuple[str, str], ...]:
        """``(module, protected goal)``: a protected goal in a module's delete list."""
        return self.graph.get("protected_links", ())


@dataclass(frozen=True)
class BehaviorNetworkSpec:
    """A validated behavior network: modules, goals, protected goals and parameters.

    ``links`` (the :class:`LinkGraph`) is computed once, on first use, and cached.
    ``warnings`` lists the non-fatal problems found while loading (a goal no module
    can achieve).
    """

    name: str
    modules: tuple[CompetenceModule, ...]
    goals: dict[str, float] = field(default_factory=dict)
    protected_goals: tuple[str, ...] = ()
    parameters: Parameters = field(default_factory=Parameters)
    source: str | None = None
    warnings: tuple[str, ...] = ()

    @cached_property
    def links(self) -> LinkGraph:
        return LinkGraph.from_modules(self.modules, self.goals, self.protected_goals)

    @cached_property
    def propositions(self) -> frozenset[str]:
        out: set[str] = set(self.goals) | set(self.protected_goals)
        for m in self.modules:
            out.update(m.preconditions, m.add, m.delete)
        return frozenset(out)

    @property
    def module_names(self) -> list[str]:
        return [m.name for m in self.modules]

    def module(self, name: str) -> CompetenceModule:
        """The module called ``name``; a typo gets "did you mean"."""
        for m in self.modules:
            if m.name == name:
                return m
        raise UnknownNameError("module", name, self.module_names, file=self.source)

    def with_parameters(self, **overrides: float) -> "BehaviorNetworkSpec":
        """A copy with some parameters replaced (validated; a misspelled name is an error)."""
        for key in overrides:
            if key not in _PARAM_NAMES:
                raise UnknownNameInNetworkError("parameter", key, _PARAM_NAMES, file=self.source,
                                       key_path=["parameters", key])
        values = {**self.parameters.to_dict(), **overrides}
        params = _build_parameters(values, self.source)
        new = dataclasses.replace(self, parameters=params)
        if "links" in self.__dict__:  # links do not depend on parameters: share the cache
            new.__dict__["links"] = self.__dict__["links"]
        return new

    def to_dict(self) -> dict[str, Any]:
        """The network as a document that :func:`behavior_network_from_dict` reads back."""
        return {
            "name": self.name,
            "parameters": self.parameters.to_dict(),
            "goals": dict(self.goals),
            "protected_goals": list(self.protected_goals),
            "modules": [
                {"name": m.name, "behavior": m.behavior, "preconditions": list(m.preconditions),
                 "add": list(m.add), "delete": list(m.delete)}
                for m in self.modules
            ],
        }


def _build_parameters(values: Mapping[str, Any], file: str | None) -> Parameters:
    for key, value in values.items():
        problem = _parameter_problem(key, value)
        if problem:
            raise ModelError(problem, file=file, key_path=["parameters", key])
    return Parameters(**values)


# -- loading -----------------------------------------------------------------------


def load_behavior_network(
    path: str | os.PathLike[str], behaviors: Collection[str] | None = None
) -> BehaviorNetworkSpec:
    """Load and validate a behavior network YAML file.

    ``behaviors`` are the registered behavior names a module may run; when ``None`` the
    plugin host's are used (and the check is skipped when none is registered). ``path``
    may be a package resource (``bayesarb:paper_bn``).
    """
    path = resolve_model_path(path, error=ModelError)
    doc = load_yaml(path, ModelError)
    refuse_other_kind(doc, KIND_BEHAVIORNET, path, ModelError)
    return behavior_network_from_dict(doc, file=str(path), behaviors=behaviors)


def _err(msg: str, file: str | None, *key_path: object) -> ModelError:
    return ModelError(msg, file=file, key_path=list(key_path))


def _unknown_keys(raw: Mapping[Any, Any], allowed: Iterable[str], file: str | None, *where: object) -> None:
    allowed = tuple(allowed)
    for key in raw:
        if key not in allowed:
            hint = did_you_mean(str(key), allowed)
            raise _err(f"unknown key '{key}'{hint}; allowed: {', '.join(allowed)}", file, *where, str(key))


def _name(value: Any, what: str, file: str | None, *key: object) -> str:
    problem = name_problem(value, _FORBIDDEN_CHARS)
    if problem:
        raise _err(f"{what} {problem}", file, *key)
    return value


def _name_list(value: Any, what: str, file: str | None, *key: object) -> tuple[str, ...]:
    if value is None:
        return ()
    if not isinstance(value, list):
        raise _err(f"must be a list of {what} names, got {type(value).__name__}", file, *key)
    names = tuple(_name(v, what, file, *key, i) for i, v in enumerate(value))
    for i, n in enumerate(names):
        if n in names[:i]:
            raise _err(f"{what} '{n}' is listed twice", file, *key, i)
    return names


def _default_behaviors() -> list[str] | None:
    from .plugins import get_host

    names = get_host().names("behavior")
    return names or None


def behavior_network_from_dict(
    doc: Any, file: str | None = None, behaviors: Collection[str] | None = None
) -> BehaviorNetworkSpec:
    """Validate a parsed behavior network document and build the spec.

    Errors are :class:`~bayesarb.errors.ModelError` naming ``file`` and the key path
    (``modules[2].add[0]``). A goal that no module can achieve is a warning
    (:class:`UnachievableGoalWarning`), also listed in ``spec.warnings``.
    """
    if not isinstance(doc, Mapping):
        raise _err(f"a behavior network file must be a mapping with 'modules', got {type(doc).__name__}", file)
    if EXTENDS_KEY in doc:
        _unknown_keys(doc, _TOP_KEYS + (EXTENDS_KEY,) + BEHAVIORNET_EXTEND_KEYS, file)
        doc = extend_behaviornet_doc(
            doc, file, lambda base: load_behavior_network(base, behaviors=behaviors))
    _unknown_keys(doc, _TOP_KEYS, file)
    name = doc.get("name", Path(file).stem if file else "behavior_network")
    problem = name_problem(name, spaces=True)
    if problem:
        raise _err(problem, file, "name")

    raw_params = doc.get("parameters", {}) or {}
    if not isinstance(raw_params, Mapping):
        raise _err(f"must be a mapping of parameter: value, got {type(raw_params).__name__}", file, "parameters")
    for key in raw_params:
        if key not in _PARAM_NAMES:
            raise UnknownNameInNetworkError("parameter", str(key), _PARAM_NAMES, file=file,
                                            key_path=["parameters", str(key)])
    params = _build_parameters({**Parameters().to_dict(), **raw_params}, file)

    raw_goals = doc.get("goals", {}) or {}
    goals: dict[str, float] = {}
    if isinstance(raw_goals, list):  # shorthand: a list of goals, each of strength 1
        for g in _name_list(raw_goals, "goal", file, "goals"):
            goals[g] = 1.0
    elif isinstance(raw_goals, Mapping):
        for g, strength in raw_goals.items():
            g = _name(g, "goal", file, "goals")
            if isinstance(strength, bool) or not isinstance(strength, (int, float)):
                raise _err(f"goal strength must be a number, got {strength!r}", file, "goals", g)
            if not math.isfinite(strength) or strength < 0:
                raise _err(f"goal strength must be finite and >= 0, got {strength!r}", file, "goals", g)
            if strength > PARAMETER_SCALE:
                raise _err(f"goal strength must be at most {PARAMETER_SCALE:g}, got {strength!r}", file, "goals", g)
            goals[g] = float(strength)
    else:
        raise _err(f"must be a mapping of proposition: strength, got {type(raw_goals).__name__}", file, "goals")

    protected = _name_list(doc.get("protected_goals", []), "protected goal", file, "protected_goals")

    raw_modules = doc.get("modules")
    if not isinstance(raw_modules, list) or not raw_modules:
        raise _err("must be a non-empty list of modules", file, "modules")
    if behaviors is None:
        behaviors = _default_behaviors()
    modules: list[CompetenceModule] = []
    seen: dict[str, int] = {}
    for i, raw in enumerate(raw_modules):
        if not isinstance(raw, Mapping):
            raise _err(f"a module must be a mapping, got {type(raw).__name__}", file, "modules", i)
        _unknown_keys(raw, _MODULE_KEYS, file, "modules", i)
        mname = _name(raw.get("name"), "module name", file, "modules", i, "name")
        if mname in seen:
            raise _err(f"duplicate module '{mname}' (first at modules[{seen[mname]}])", file, "modules", i, "name")
        seen[mname] = i
        behavior = raw.get("behavior", mname)
        behavior = _name(behavior, "behavior", file, "modules", i, "behavior")
        if behaviors is not None and behavior not in behaviors:
            raise UnknownNameInNetworkError("behavior", behavior, behaviors, file=file,
                                   key_path=["modules", i, "behavior"])
        pre = _name_list(raw.get("preconditions"), "proposition", file, "modules", i, "preconditions")
        add = _name_list(raw.get("add"), "proposition", file, "modules", i, "add")
        delete = _name_list(raw.get("delete"), "proposition", file, "modules", i, "delete")
        modules.append(CompetenceModule(mname, behavior, pre, add, delete))

    found: list[str] = []
    achievable = {j for m in modules for j in m.add}
    threatened = {j for m in modules for j in m.delete}
    notes: list[tuple[str, type[BehaviorNetworkWarning]]] = [
        (f"goals.{g}: no module has '{g}' in its add list, so no module can achieve this goal",
         UnachievableGoalWarning) for g in goals if g not in achievable]
    notes += [(f"protected_goals[{k}]: no module has '{g}' in its delete list, so protecting it takes "
               "activation from no module", IdleProtectedGoalWarning)
              for k, g in enumerate(protected) if g not in threatened]
    for msg, category in notes:
        found.append(msg)
        warnings.warn(f"{file}: {msg}" if file else msg, category, stacklevel=2)
    return BehaviorNetworkSpec(
        name=name, modules=tuple(modules), goals=goals, protected_goals=protected,
        parameters=params, source=file, warnings=tuple(found),
    )
