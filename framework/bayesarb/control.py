"""The control loop of DESIGN §3, world-agnostic, in three parts.

* **Building a run** — :class:`Controller` (like ``gymnasium.make``): every plugin the
  scenario names is resolved on the controller's host and built with its options, the
  perception's contract with both networks is checked (:meth:`Controller.check_contract`),
  and the world, when built, is checked for the capabilities its sensors require. So
  ``bayesarb validate`` can build one and report what ``run`` would.
* **One tick** — :meth:`Episode.step` (an :class:`Episode` comes from
  :meth:`Controller.start`) returns a typed :class:`StepResult`::

    readings = {sensor: sensor.read(world, rng)}
    percept  = perception.perceive(readings, previous behavior)      -> propositions P, evidence E
    beta     = compute_bias(model, engine.posteriors(E), ξ)          (bias "bayes"; β ≡ 0 with bias "off";
                                                                       bias "oracle" infers from the ground truth;
                                                                       untraced: engine.marginals(E, β's nodes))
    record   = behavior_network.step(P, beta)                        -> the selected module, or none
    command  = the running behavior's motor command on the current readings
    world.step(command)                                              -> observation, contacts
    rules.judge(...)                                                 -> goal / time-out events, outcome

  The episode rules (:mod:`bayesarb.episode`) alone decide when an episode ends.
* **Observers** — :class:`MetricsCollector` (the episode summary) and
  :class:`TraceWriter` (the trace rows) read each :class:`StepResult`;
  :meth:`Controller.run` runs the steps with both.

When no module is selected (θ is being lowered), the behavior that ran last keeps
running; before any selection the robot stands still. A controller built with ``drive``
has no networks at all: that one behavior commands every tick.

Behavior lifecycle (see :class:`bayesarb.interfaces.Behavior`): every behavior's
``reset()`` at the start of each episode; ``on_selected()`` when its module starts
running (it was not running the tick before) and ``on_deselected()`` when another
module takes over, both before that tick's ``command``.

A perception with ``receives_command`` gets the motor command sent the tick before
(``perceive(readings, previous_behavior, command=...)``). What counts as an avoidance is
the robot kit's (:mod:`bayesarb.kit`); the core names no robot.
"""

from __future__ import annotations

import functools
import math
from collections import Counter, defaultdict
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from .bayesnet import BayesianNetwork, Evidence, shared_bayesnet
from .bias import bias_nodes, compute_bias
from .episode import EpisodeRules
from .errors import InputError, ScenarioError, UnknownNameError
from .interfaces import (NO_BEHAVIOR, ArenaCheckedMotion, Event, KnowsLayout, MotorCommand, Observation, Percept,
                         Pose, Sensor, TickRecord, missing_capabilities)
from .kit import RobotTerms
from .plugins import PluginHost, get_host
from .scenario import Scenario, sample_layout

__all__ = ["ARMS", "BIAS_MODES", "Controller", "Episode", "EpisodeResult", "MetricsCollector", "StepResult",
           "TraceWriter", "run_episode"]

#: the paper's two arms (``bayesarb.arms`` registers them with every other arm)
ARMS = ("baseline", "proposed")
#: where β comes from: the Bayesian network on the perception's evidence, nowhere (β ≡ 0),
#: or the same network on the world's ground truth (the perception kit's ``truth``)
BIAS_MODES = ("bayes", "off", "oracle")


@dataclass
class EpisodeResult:
    """The outcome of one episode: a JSON-ready summary and, on request, the per-tick trace."""

    summary: dict[str, Any]
    trace: list[dict[str, Any]] = field(default_factory=list)
    events: list[Event] = field(default_factory=list)


def _vec(a: Any) -> Any:
    return np.round(np.asarray(a, dtype=float), 6).tolist()


class Controller:
    """Everything one scenario needs, built once and reused across episodes.

    ``arm`` labels the episodes. ``bias`` is one of :data:`BIAS_MODES`; by default
    ``"off"`` for the arm ``"baseline"`` (β ≡ 0: the same network, parameters and
    perception, without the engine's bias) and ``"bayes"`` for any other. ``drive`` names a
    registered behavior that commands every tick with no behavior or Bayesian network
    (a reactive controller); the perception still runs, for the trace.
    """

    def __init__(self, scenario: Scenario, arm: str = "proposed", host: PluginHost | None = None, *,
                 bias: str | None = None, drive: str | None = None) -> None:
        from .behaviornet import load_behavior_network  # the module is light; imported here for start-up speed

        bias = bias if bias is not None else ("off" if arm == "baseline" else "bayes")
        if bias not in BIAS_MODES:
            raise UnknownNameError("bias", bias, BIAS_MODES, file=scenario.source, key_path=f"arms.{arm}.bias")
        self.scenario = scenario
        self.arm = arm
        self.bias = bias
        self.drive = drive
        host = host or get_host()
        self.host = host
        ctrl = scenario.controller
        src = scenario.source
        where = {"file": src}
        self.world_item = host.get("world", scenario.world, key_path="world", **where)
        perception_item = host.get("perception", ctrl.perception, key_path="controller.perception", **where)
        self.perception = perception_item.build(options=ctrl.perception_params, file=src,
                                                key_path="controller.perception_params")
        # the ground truth in the perception's own terms, when its kit declares one
        # (``truth`` metadata: ``factory(scenario)`` with reset/update/states)
        self.truth_factory = perception_item.metadata.get("truth")
        # the kit's words for an avoidance (which behaviors turn away, which proposition
        # means an obstacle is near), declared when it registered its perception
        self.robot_terms = RobotTerms.from_metadata(perception_item.metadata)
        self.rules = EpisodeRules(scenario)
        self.max_speed = scenario.robot.max_speed
        self.sensors = {}
        # the perception's sensors, then any other sensor the scenario configures (its
        # readings reach the behaviors and the trace)
        for name in [*self.perception.sensors, *(n for n in scenario.sensors if n not in self.perception.sensors)]:
            sensor_spec = scenario.sensors.get(name)
            params = dict(sensor_spec.params) if sensor_spec is not None else {}
            if "noise" in params:  # the control loop passes the noise itself
                raise ScenarioError(f"the noise is set by sensors.{name}.noise (or the scenario's noise), "
                                    "not among the sensor's params", file=src, key_path=f"sensors.{name}.params.noise")
            self.sensors[name] = host.get("sensor", name, key_path=f"sensors.{name}", **where).build(
                options=params, fixed={"noise": scenario.sensor_noise(name)}, file=src,
                key_path=f"sensors.{name}.params")
        for i, mspec in enumerate(scenario.moving_obstacles):
            # the world builds motions per episode; one throwaway build here checks their options
            motion = host.get("motion", mspec.motion, key_path=f"moving_obstacles[{i}].motion", **where).build(
                options=mspec.params, fixed={"speed": mspec.speed}, file=src,
                key_path=f"moving_obstacles[{i}].params")
            problem = motion.arena_problem(scenario.arena.width, scenario.arena.height) \
                if isinstance(motion, ArenaCheckedMotion) else None
            if problem is not None:
                raise ScenarioError(problem[1], file=src, key_path=f"moving_obstacles[{i}].params.{problem[0]}")
        self.model: BayesianNetwork | None = None
        self.engine = None
        self.network = None
        self.behaviors = {}
        if drive is not None:
            # no networks: one behavior drives (its parameters from behavior_params)
            self.behaviors[drive] = host.get("behavior", drive, key_path=f"arms.{arm}.drive", **where).build(
                options=ctrl.behavior_params.get(drive, {}), file=src, key_path=f"controller.behavior_params.{drive}")
            self.spec = None
            self.xi, self.module_names, self.behavior_of = 0.0, [drive], {drive: drive}
            self._evidence_nodes: set[str] = set()
            self.bias_reads: tuple[str, ...] = ()
            self._world = None
            self.avoidance = self._avoidance_rule()
            return
        try:
            # the behaviors this run can use are its own host's (never the process's default host)
            spec = load_behavior_network(ctrl.behavior_network, behaviors=host.names("behavior"))
        except InputError as exc:
            raise ScenarioError(f"the referenced behavior network is invalid: {exc}", file=src,
                                key_path="controller.behavior_network") from None
        if ctrl.parameters:
            try:
                spec = spec.with_parameters(**ctrl.parameters)
            except InputError as exc:  # the override is in the scenario, not the network file
                raise ScenarioError(exc.problem, file=src,
                                    key_path="controller." + (exc.key_path or "parameters")) from None
        self.spec = spec
        if scenario.expect is not None and arm == scenario.expect.arm:  # about that arm's network alone
            _check_expected_modules(scenario, spec)
        self.network = host.get("dynamics", ctrl.dynamics, key_path="controller.dynamics", **where).factory(spec)
        used = {m.behavior for m in spec.modules}
        for name in ctrl.behavior_params:
            if name not in used:
                raise UnknownNameError("behavior in controller.behavior_params", name, used, file=src,
                                       key_path=f"controller.behavior_params.{name}")
        for i, m in enumerate(spec.modules):
            item = host.get("behavior", m.behavior, file=spec.source, key_path=f"modules[{i}].behavior")
            self.behaviors[m.name] = item.build(options=ctrl.behavior_params.get(m.behavior, {}), file=src,
                                                key_path=f"controller.behavior_params.{m.behavior}")
            missing = [n for n in getattr(self.behaviors[m.name], "sensors", ()) if n not in self.sensors]
            if missing:
                raise ScenarioError(
                    f"behavior '{m.behavior}' (module '{m.name}') reads the sensor(s) {', '.join(missing)}, which "
                    f"this run does not have (its sensors: {', '.join(self.sensors)}, from perception "
                    f"'{ctrl.perception}' and sensors:): add them under sensors:, or change these parameters",
                    file=src,
                    key_path=f"controller.behavior_params.{m.behavior}")
        if ctrl.bayesian_network is not None:
            try:
                self.model = shared_bayesnet(ctrl.bayesian_network)
            except InputError as exc:
                raise ScenarioError(f"the referenced Bayesian network is invalid: {exc}", file=src,
                                    key_path="controller.bayesian_network") from None
            for e, effect in enumerate(self.model.effects):
                for state, module in effect.behaviors.items():
                    if module is not None and module not in self.behaviors:
                        # the modules are the behavior network's (spec.source); the mistake is here
                        raise UnknownNameError("module", module, self.behaviors, file=self.model.source,
                                               key_path=f"effects[{e}].behaviors.{state}")
            self.check_contract()
            if bias != "off":
                self.engine = host.get("engine", ctrl.engine, key_path="controller.engine", **where).build(
                    self.model, options=ctrl.engine_options, file=src, key_path="controller.engine_options")
        elif bias != "off":
            raise ScenarioError(f"the {arm} arm (bias {bias}) needs controller.bayesian_network", file=src,
                                key_path="controller.bayesian_network")
        if bias == "oracle":
            self.make_truth()  # fails now, not mid-run, when the perception has no ground truth
        self._evidence_nodes = set(self.model.node_names) if self.model is not None else set()
        #: the nodes whose posteriors β reads
        self.bias_reads = bias_nodes(self.model) if self.model is not None else ()
        self.xi = float(spec.parameters.xi)
        self.module_names = [m.name for m in spec.modules]
        self.behavior_of = {m.name: m.behavior for m in spec.modules}
        self._world = None
        self.avoidance = self._avoidance_rule()

    def _avoidance_rule(self) -> RobotTerms:
        """The kit's avoidance rule in this controller's module names (a module starts an
        avoidance when the behavior it runs is one of the kit's avoidance behaviors)."""
        terms = self.robot_terms
        modules = frozenset(m for m, b in self.behavior_of.items() if b in terms.avoidance_behaviors)
        return RobotTerms(modules, terms.obstacle_near, terms.behavior_order)

    # -- the perception's contract ---------------------------------------------------
    def check_contract(self) -> None:
        """Cross-check the perception against both networks (raises :class:`InputError`).

        * every precondition of a module is a proposition the perception can produce
          (when it declares ``propositions``): otherwise the module can never run;
        * every evidence node the perception gives that the Bayesian network also has
          lists the same states in the same order (when it declares ``evidence_nodes``):
          likelihoods are per state, in order;
        * when the Bayesian network has the perception's ``previous_behavior_node``, that
          node has a state for every behavior a module runs (and for
          :data:`~bayesarb.interfaces.NO_BEHAVIOR`), and the perception can report each of
          those behaviors (``reported_behaviors``): a behavior it cannot report would reach
          the network as "none", the same as nothing selected.
        """
        p, spec, model = self.perception, self.spec, self.model
        if spec is None:
            return  # a controller that drives one behavior has no networks to check against
        src = self.scenario.source
        name = self.scenario.controller.perception
        if p.propositions is not None:
            known = set(p.propositions)
            for i, m in enumerate(spec.modules):
                for j, prop in enumerate(m.preconditions):
                    if prop not in known:
                        raise UnknownNameError(
                            f"precondition (perception '{name}' never produces it, so module '{m.name}' "
                            "could never run)", prop, known, file=spec.source,
                            key_path=["modules", i, "preconditions", j])
        if model is None:
            return
        for node, states in (p.evidence_nodes or {}).items():
            if node in model and tuple(model.node(node).states) != tuple(states):
                if node == p.previous_behavior_node:
                    continue  # checked below: the model may know more behaviors
                have = list(model.node(node).states)
                how = ("the same states in another order: reorder them (and the CPT) to match"
                       if sorted(have) == sorted(states) else "other states")
                raise InputError(
                    f"node '{node}' has states {have}, but perception '{name}' (controller.perception of "
                    f"{src}) gives evidence over {list(states)} in that order; these are {how}",
                    file=model.source, key_path=f"nodes[{model.index[node]}] ({node}).states")
        node = p.previous_behavior_node
        if node is None or node not in model:
            return
        states = set(model.node(node).states)
        reported = set(p.reported_behaviors or ())
        needed = sorted({m.behavior for m in spec.modules})
        for behavior in [*needed, NO_BEHAVIOR]:
            if behavior not in states:
                module = next((m.name for m in spec.modules if m.behavior == behavior), None)
                runs = f" (module '{module}' runs it)" if module else " (before anything is selected)"
                raise InputError(
                    f"node '{node}' has no state '{behavior}'{runs}; add one, e.g. with extends: and "
                    f"add_states: {{{node}: {{{behavior}: {NO_BEHAVIOR}}}}}", file=model.source,
                    key_path=f"nodes[{model.index[node]}] ({node}).states")
        for behavior in needed:
            if behavior not in reported:
                raise InputError(
                    f"perception '{name}' cannot report behavior '{behavior}' as {node} (it reports "
                    f"{', '.join(sorted(reported)) or 'none'}); the network would see '{NO_BEHAVIOR}' instead. "
                    f"Give the perception the behavior (khepera: perception_params: {{behaviors: [{behavior}]}})",
                    file=src, key_path="controller.perception_params")

    # -- helpers -------------------------------------------------------------------
    def make_world(self) -> Any:
        """The scenario's world, built once (with this controller's host, for the motions
        of its moving obstacles) and checked for every capability the sensors require."""
        if self._world is None:
            item = self.world_item
            world = item.build(self.scenario, fixed={"host": self.host} if item.accepts("host") else None)
            for name, sensor in self.sensors.items():
                missing = missing_capabilities(world, sensor.requires if isinstance(sensor, Sensor) else ())
                if missing:  # the scenario pairs a sensor with a world that cannot serve it
                    world.close()
                    raise ScenarioError(f"sensor '{name}' needs a world with {', '.join(missing)}; world "
                                        f"'{self.scenario.world}' ({type(world).__name__}) has not",
                                        file=self.scenario.source, key_path="world")
            self._world = world
        return self._world

    def close(self) -> None:
        if self._world is not None:
            self._world.close()
            self._world = None

    def filter_evidence(self, ev: Evidence) -> Evidence:
        """``ev`` without the nodes the Bayesian network lacks."""
        # the perception may observe more than a given network models; evidence on nodes the
        # network lacks is dropped (documented in docs/format-scenario.md)
        keep = self._evidence_nodes
        if keep.issuperset(ev.hard) and keep.issuperset(ev.soft):
            return ev  # nothing to drop: the same evidence, without copying it
        return Evidence(
            hard={k: v for k, v in ev.hard.items() if k in keep},
            soft={k: v for k, v in ev.soft.items() if k in keep},
        )

    # -- one episode -----------------------------------------------------------------
    def make_truth(self) -> Any:
        """A ground-truth tracker for this scenario (the perception kit's ``truth``)."""
        if self.truth_factory is None:
            raise ScenarioError(f"perception '{self.scenario.controller.perception}' declares no ground truth "
                                "(the 'truth' metadata of its registration)", file=self.scenario.source,
                                key_path="controller.perception")
        return self.truth_factory(self.scenario)

    def start(self, seed: int, truth: bool = False, detail: bool = True) -> Episode:
        """A new episode from ``seed``, reset and ready for its first :meth:`Episode.step`;
        ``truth`` tracks the world's true situation (always tracked with bias "oracle").
        With ``detail=False`` (nothing will show the steps' β in detail) each step's
        ``posteriors`` holds only the nodes β reads (:func:`~bayesarb.bias.bias_nodes`)
        and its ``effects`` is empty: the same β, without the rest."""
        return Episode(self, int(seed), truth, detail)

    def run(self, seed: int, trace: bool = False, on_tick: Callable[[dict[str, Any]], None] | None = None,
            truth: bool = False) -> EpisodeResult:
        """One episode from ``seed``. ``trace`` keeps the per-tick rows; ``truth`` adds to
        each row the world's true situation when the tick's readings were taken (the
        perception kit's ground truth, ``row["truth"]``); ``on_tick`` receives each row
        as it is made."""
        writer = TraceWriter(keep=trace, on_row=on_tick, truth=truth) if trace or on_tick is not None else None
        # only a trace row shows every posterior and β effect by effect; the summary needs neither
        episode = self.start(seed, truth, detail=writer is not None)
        metrics = MetricsCollector(episode)
        step, collect = episode.step, metrics.collect
        result = step()
        while True:
            collect(result)
            if writer is not None:
                writer.write(result)
            if result.outcome is not None:
                break
            result = step()
        return EpisodeResult(metrics.summary(result), writer.rows if writer is not None else [], metrics.events)


@dataclass(slots=True)
class StepResult:
    """One tick, as the observers see it (:class:`TraceWriter`, :class:`MetricsCollector`).

    ``readings``, ``percept``, ``posteriors``, ``bias``/``effects`` (the β report of
    :func:`~bayesarb.bias.compute_bias`), the network's ``record`` and ``selected`` are
    what the tick decided on; ``running`` is the module whose behavior sent ``command``;
    ``before`` is the robot's pose when the readings were taken, ``observation`` and
    ``events`` what the world step gave (with the episode rules' goal and time-out
    events). ``situation`` is the ground truth when the readings were taken (``None``
    unless tracked). ``outcome`` is ``None`` while the episode goes on. In an episode
    started with ``detail=False`` ``posteriors`` holds only the nodes β reads and
    ``effects`` is empty.
    """

    tick: int
    readings: dict[str, np.ndarray]
    percept: Percept
    posteriors: dict[str, np.ndarray] | None
    bias: dict[str, float]
    effects: list[dict[str, Any]]
    record: TickRecord | None
    selected: str | None
    running: str | None
    command: MotorCommand
    before: Pose
    observation: Observation
    events: list[Event]
    starts_avoidance: bool
    situation: Any = None
    truth_states: dict[str, str] | None = None
    outcome: str | None = None
    collided_with: str | None = None


class Episode:
    """One episode of a :class:`Controller`: the world, the perception, the networks and
    the behaviors reset from one seed; :meth:`step` runs one tick (DESIGN §3)."""

    def __init__(self, controller: Controller, seed: int, truth: bool = False, detail: bool = True) -> None:
        c = controller
        s = c.scenario
        self.controller = c
        self.seed = seed
        self.world = world = c.make_world()
        self.observation: Observation = world.reset(seed)
        if c.network is not None:
            c.network.reset()
        c.perception.reset()
        if c.engine is not None:
            c.engine.reset()  # a temporal network's filter starts the episode afresh
        for behavior in c.behaviors.values():
            behavior.reset()
        self.rng = np.random.default_rng(np.random.SeedSequence([seed, 1]))
        # the layout every world builds from the scenario and the seed (where each
        # obstacle starts, and how big it is); the world's own when it keeps it
        kept = world.layout if isinstance(world, KnowsLayout) else None
        self.layout = kept if kept is not None else sample_layout(s, seed)
        self.oracle = c.bias == "oracle"
        self.tracker: Any = None
        self.situation: Any = None
        self.track_states = truth
        if truth or self.oracle:
            self.tracker = c.make_truth()
            self.situation = self.tracker.reset(self.layout, self.observation)
        self.rules = c.rules
        self.ticks = 0
        self.running: str | None = None  # the module whose behavior is running
        self.previous_behavior: str | None = None
        self.command = MotorCommand(0.0, 0.0)
        # per-episode constants, bound once (step runs thousands of times)
        self._sensors = list(c.sensors.items())
        self._perceive = c.perception.perceive
        self._perceive_with_command = c.perception.receives_command
        # the query β needs: every posterior when the steps are shown in detail, else the
        # marginals of the nodes β reads only
        self._infer: Callable[[Evidence], dict[str, np.ndarray]] | None = None
        if c.engine is not None and c.model is not None:
            self._infer = c.engine.posteriors if detail else functools.partial(c.engine.marginals,
                                                                                nodes=c.bias_reads)
        self._detail = detail
        self._filter_evidence = c.filter_evidence
        self._model, self._xi, self._module_names = c.model, c.xi, c.module_names
        self._network_step = c.network.step if c.network is not None else None
        self._drive = c.drive
        self._starts_avoidance = c.avoidance.starts_avoidance
        self._behaviors, self._behavior_of, self._max_speed = c.behaviors, c.behavior_of, c.max_speed
        self._world_step = world.step
        self._judge = c.rules.judge

    def step(self) -> StepResult:
        """One tick: sense, perceive, infer β, select, command, step the world, judge."""
        world, rng = self.world, self.rng
        readings = {name: sensor.read(world, rng) for name, sensor in self._sensors}
        if self._perceive_with_command:
            percept = self._perceive(readings, self.previous_behavior, command=self.command)
        else:
            percept = self._perceive(readings, self.previous_behavior)
        posteriors = None
        bias: dict[str, float] = _NO_BIAS
        effects: list[dict[str, Any]] = []
        situation = self.situation
        if self._infer is not None:
            if self.oracle:
                # the true situation as hard evidence; the perception's hard evidence
                # (the previous behavior) is exact already, its soft evidence is dropped
                evidence = Evidence(hard={**percept.evidence.hard, **self.tracker.states(situation)})
            else:
                evidence = percept.evidence
            posteriors = self._infer(self._filter_evidence(evidence))
            bias, effects = compute_bias(self._model, posteriors, self._xi, self._module_names,  # type: ignore[arg-type]
                                         self._detail)
        if self._network_step is not None:
            record = self._network_step(percept.propositions, bias)
            selected = record.selected
        else:
            record, selected = None, self._drive
        running = self.running
        avoids = False
        if selected is not None:
            avoids = self._starts_avoidance(selected, running, percept.propositions)
            if selected != running:
                if running is not None:
                    self._behaviors[running].on_deselected()
                self._behaviors[selected].on_selected()
                self.running = running = selected
        if running is not None:
            behavior = self._behaviors[running]
            self.command = (behavior.command(readings, self._max_speed, percept=percept)
                            if behavior.receives_percept else behavior.command(readings, self._max_speed))
            self.previous_behavior = self._behavior_of[running]
        before = self.observation.robot
        obs, world_events = self._world_step(self.command)
        self.observation = obs
        self.ticks = ticks = self.ticks + 1
        verdict = self._judge(ticks, obs, world_events)
        states = None
        if self.tracker is not None:
            if self.track_states:
                states = self.tracker.states(situation)
            self.situation = self.tracker.update(obs)
        return StepResult(ticks - 1, readings, percept, posteriors, bias, effects, record, selected, running,
                          self.command, before, obs, verdict.events, avoids, situation, states,
                          verdict.outcome, verdict.collided_with)


class MetricsCollector:
    """Observes an episode's ticks and makes its summary: path length, the smallest
    clearance to a moving obstacle, avoidances, ticks per module, every event."""

    def __init__(self, episode: Episode) -> None:
        self.controller = episode.controller
        self.seed = episode.seed
        self.robot_radius = self.controller.scenario.robot.diameter / 2
        # every moving obstacle's radius; a body the world reports that the scenario does
        # not list counts as a robot of the controlled robot's size
        self.radius_of: defaultdict[str, float] = defaultdict(lambda: self.robot_radius)
        self.radius_of.update((m.name, m.diameter / 2) for m in episode.layout.moving)
        self.path = 0.0
        self.min_clearance = math.inf
        self.avoidances = 0
        self.counts: Counter[str] = Counter()
        self.events: list[Event] = []

    def collect(self, step: StepResult) -> None:
        if step.starts_avoidance:
            self.avoidances += 1
        if step.running is not None:
            self.counts[step.running] += 1
        robot, before = step.observation.robot, step.before
        rx, ry = robot.x, robot.y
        self.path += math.hypot(rx - before.x, ry - before.y)
        clearance = self.min_clearance
        r_robot, radius_of = self.robot_radius, self.radius_of
        for name, pose in step.observation.obstacles.items():
            d = math.hypot(rx - pose.x, ry - pose.y) - r_robot - radius_of[name]
            if d < clearance:
                clearance = d
        self.min_clearance = clearance
        if step.events:
            self.events.extend(step.events)

    def summary(self, last: StepResult) -> dict[str, Any]:
        c = self.controller
        s = c.scenario
        return {
            "scenario": s.name,
            "seed": self.seed,
            "arm": c.arm,
            "world": s.world,
            "engine": s.controller.engine if c.engine is not None else None,
            "outcome": last.outcome,
            "collided_with": last.collided_with,
            "ticks": last.tick + 1,
            "time_s": round(float(last.observation.time), 6),
            "path_length_m": round(self.path, 6),
            "min_clearance_m": None if math.isinf(self.min_clearance) else round(self.min_clearance, 6),
            "avoidances": self.avoidances,
            "behaviors": dict(sorted(self.counts.items())),
        }


class TraceWriter:
    """Observes an episode's ticks and writes one JSON-ready trace row per tick
    (``docs/format-trace.md``): kept (``keep``) and/or handed to ``on_row``; with
    ``truth`` each row has the ground truth too (``row["truth"]``)."""

    def __init__(self, keep: bool = True, on_row: Callable[[dict[str, Any]], None] | None = None,
                 truth: bool = False) -> None:
        self.rows: list[dict[str, Any]] = []
        self.keep = keep
        self.on_row = on_row
        self.truth = truth

    def write(self, step: StepResult) -> dict[str, Any]:
        obs, percept, posteriors = step.observation, step.percept, step.posteriors
        row = {
            "tick": step.tick,
            "time": obs.time,
            "pose": [obs.robot.x, obs.robot.y, obs.robot.heading],
            "obstacles": {n: [p.x, p.y, p.heading] for n, p in obs.obstacles.items()},
            "readings": {n: _vec(r) for n, r in step.readings.items()},
            "propositions": sorted(percept.propositions),
            "evidence": {
                "hard": dict(percept.evidence.hard),
                "soft": {k: _vec(v) for k, v in percept.evidence.soft.items()},
            },
            "posteriors": None if posteriors is None else {k: _vec(v) for k, v in posteriors.items()},
            "bias": step.bias,
            "effects": step.effects,
            "record": None if step.record is None else step.record.to_json(),
            "selected": step.selected,
            "running": step.running,
            "command": [step.command.left, step.command.right],
            "events": [{"kind": e.kind, "body": e.body, "other": e.other} for e in step.events],
        }
        if self.truth:
            # the raw situation and, for learning, its situation-node states
            row["truth"] = {**step.situation.to_json(), "states": step.truth_states}
        if self.keep:
            self.rows.append(row)
        if self.on_row is not None:
            self.on_row(row)
        return row


_NO_BIAS: dict[str, float] = {}


def _check_expected_modules(scenario: Scenario, spec: Any) -> None:
    """``expect.behaviors_present`` / ``behaviors_absent`` name modules of the network: a
    typo would pass (or fail) vacuously. A module in both lists is an expectation no run
    can meet, and one named twice in a list is a slip: both are bad input too."""
    if scenario.expect is None:
        return
    names = spec.module_names
    present = scenario.expect.behaviors_present
    for key in ("behaviors_present", "behaviors_absent"):
        listed = getattr(scenario.expect, key)
        for i, name in enumerate(listed):
            if name not in names:
                raise UnknownNameError(f"module (of {spec.source})", name, names, file=scenario.source,
                                       key_path=["expect", key, i])
            if name in listed[:i]:
                raise ScenarioError(f"module '{name}' is listed twice", file=scenario.source,
                                    key_path=["expect", key, i])
            if key == "behaviors_absent" and name in present:
                raise ScenarioError(f"module '{name}' is also in expect.behaviors_present "
                                    f"(at [{present.index(name)}]): no run can both run it and never run it",
                                    file=scenario.source, key_path=["expect", key, i])


def run_episode(scenario: Scenario, seed: int | None = None, arm: str = "proposed", trace: bool = False,
                host: PluginHost | None = None, truth: bool = False) -> EpisodeResult:
    """Build arm ``arm`` (registered or scenario-defined) for ``scenario`` and run one
    episode (seed defaults to the scenario's); ``truth`` adds the ground truth to every
    trace row."""
    from .arms import build_arm, check_arms

    check_arms(scenario, [arm], host=host, option="--arm")
    controller = build_arm(scenario, arm, host)
    try:
        return controller.run(scenario.seed if seed is None else int(seed), trace=trace, truth=truth)
    finally:
        controller.close()
