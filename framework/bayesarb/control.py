"""The control loop of DESIGN §3, world-agnostic.

One tick::

    readings = {sensor: sensor.read(world, rng)}
    percept  = perception.perceive(readings, previous behavior)      -> propositions P, evidence E
    beta     = compute_bias(model, engine.posteriors(E), ξ)          (bias "bayes"; β ≡ 0 with bias "off";
                                                                       bias "oracle" infers from the ground truth)
    record   = behavior_network.step(P, beta)                        -> the selected module, or none
    command  = the running behavior's motor command on the current readings
    world.step(command)                                              -> observation, events

When no module is selected (θ is being lowered), the behavior that ran last keeps
running; before any selection the robot stands still. A controller built with ``drive``
has no networks at all: that one behavior commands every tick.

Behavior lifecycle (see :class:`bayesarb.interfaces.Behavior`): every behavior's
``reset()`` at the start of each episode; ``on_selected()`` when its module starts
running (it was not running the tick before) and ``on_deselected()`` when another
module takes over, both before that tick's ``command``.

Everything a run needs is resolved and cross-checked when the controller is built (so
``bayesarb validate`` can build one and report what ``run`` would): plugin names and
their options, the behavior network's behaviors, the Bayesian network's effect modules,
and the perception's contract with both networks (:meth:`Controller.check_contract`).
"""

from __future__ import annotations

import math
from collections import Counter
from collections.abc import Callable, Collection, Iterator
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from .bayesnet import BayesianNetwork, Evidence, compute_bias, load_bayesnet
from .errors import InputError, ScenarioError, UnknownNameError
from .interfaces import NO_BEHAVIOR, Event, MotorCommand, Observation
from .plugins import PluginHost, get_host
from .scenario import Scenario

__all__ = ["ARMS", "BIAS_MODES", "Controller", "EpisodeResult", "run_episode", "starts_avoidance"]

#: the paper's two arms (``bayesarb.arms`` registers them with every other arm)
ARMS = ("baseline", "proposed")
#: where β comes from: the Bayesian network on the perception's evidence, nowhere (β ≡ 0),
#: or the same network on the world's ground truth (the perception kit's ``truth``)
BIAS_MODES = ("bayes", "off", "oracle")
TURNS = ("turn_left", "turn_right")


def starts_avoidance(selected: str | None, running: str | None, propositions: Collection[str]) -> bool:
    """Whether a tick starts an avoidance manoeuvre: a turn is selected that was not
    already running, while ``near_obstacle`` holds (the episode summary counts these,
    the plots mark them)."""
    return selected in TURNS and selected != running and "near_obstacle" in propositions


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
        self.sensors = {}
        # the perception's sensors, then any other sensor the scenario configures (its
        # readings reach the behaviors and the trace)
        for name in [*self.perception.sensors, *(n for n in scenario.sensors if n not in self.perception.sensors)]:
            spec = scenario.sensors.get(name)
            params = dict(spec.params) if spec is not None else {}
            if "noise" in params:  # the control loop passes the noise itself
                raise ScenarioError(f"the noise is set by sensors.{name}.noise (or the scenario's noise), "
                                    "not among the sensor's params", file=src, key_path=f"sensors.{name}.params.noise")
            self.sensors[name] = host.get("sensor", name, key_path=f"sensors.{name}", **where).build(
                options=params, fixed={"noise": scenario.sensor_noise(name)}, file=src,
                key_path=f"sensors.{name}.params")
        for i, mspec in enumerate(scenario.moving_obstacles):
            # the world builds motions per episode; one throwaway build here checks their options
            host.get("motion", mspec.motion, key_path=f"moving_obstacles[{i}].motion", **where).build(
                options=mspec.params, fixed={"speed": mspec.speed}, file=src,
                key_path=f"moving_obstacles[{i}].params")
        self.model: BayesianNetwork | None = None
        self.engine = None
        self.network = None
        self.behaviors = {}
        if drive is not None:
            # no networks: one behavior drives (its parameters from behavior_params)
            self.behaviors[drive] = host.get("behavior", drive, key_path=f"arms.{arm}.drive", **where).build(
                options=ctrl.behavior_params.get(drive, {}), file=src, key_path=f"controller.behavior_params.{drive}")
            self.spec = None
            self.xi, self.module_names, self._behavior_of = 0.0, [drive], {drive: drive}
            self._evidence_nodes: set[str] = set()
            self._world = None
            return
        try:
            spec = load_behavior_network(ctrl.behavior_network, behaviors=host.names("behavior") or None)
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
        if ctrl.bayesian_network is not None:
            try:
                self.model = load_bayesnet(ctrl.bayesian_network)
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
        self.xi = float(spec.parameters.xi)
        self.module_names = [m.name for m in spec.modules]
        self._behavior_of = {m.name: m.behavior for m in spec.modules}
        self._world = None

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
        if self._world is None:
            self._world = self.world_item.factory(self.scenario)
        return self._world

    def close(self) -> None:
        if self._world is not None:
            self._world.close()
            self._world = None

    def _filter_evidence(self, ev: Evidence) -> Evidence:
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

    def run(self, seed: int, trace: bool = False, on_tick: Callable[[dict[str, Any]], None] | None = None,
            truth: bool = False) -> EpisodeResult:
        """One episode from ``seed``. ``trace`` keeps the per-tick rows; ``truth`` adds to
        each row the world's true situation when the tick's readings were taken (the
        perception kit's ground truth, ``row["truth"]``)."""
        s = self.scenario
        world = self.make_world()
        obs: Observation = world.reset(int(seed))
        if self.network is not None:
            self.network.reset()
        self.perception.reset()
        if self.engine is not None:
            self.engine.reset()  # a temporal network's filter starts the episode afresh
        for behavior in self.behaviors.values():
            behavior.reset()
        rng = np.random.default_rng(np.random.SeedSequence([int(seed), 1]))
        layout = getattr(world, "layout", None)
        tracker = None
        oracle = self.bias == "oracle"
        if truth or oracle:
            from .scenario import sample_layout

            tracker = self.make_truth()
            situation = tracker.reset(layout if layout is not None else sample_layout(s, int(seed)), obs)
        radii = {m.name: m.diameter / 2 for m in layout.moving} if layout is not None else {}
        r_robot = s.robot.diameter / 2
        running: str | None = None  # module whose behavior is running
        previous_behavior: str | None = None
        command = MotorCommand(0.0, 0.0)
        counts: Counter[str] = Counter()
        selections: list[str | None] = []
        rows: list[dict[str, Any]] = []
        events_all: list[Event] = []
        path = 0.0
        min_clear = math.inf
        avoidances = 0
        outcome = "timeout"
        collided_with = None
        tick = 0
        max_ticks = int(math.ceil(s.time_limit / s.control_step)) + 1
        # per-episode constants, bound once (the loop below runs thousands of times)
        sensors = list(self.sensors.items())
        perceive = self.perception.perceive
        engine, model = self.engine, self.model
        infer = engine.posteriors if engine is not None and model is not None else None
        filter_evidence = self._filter_evidence
        xi, module_names = self.xi, self.module_names
        network_step = self.network.step if self.network is not None else None
        behaviors = self.behaviors
        behavior_of = self._behavior_of
        drive = self.drive
        max_speed = s.robot.max_speed
        world_step = world.step
        time_limit = s.time_limit - 1e-9
        hypot = math.hypot
        no_bias: dict[str, float] = {}
        while True:
            readings = {name: sensor.read(world, rng) for name, sensor in sensors}
            percept = perceive(readings, previous_behavior)
            posteriors = None
            bias: dict[str, float] = no_bias
            bias_report: list[dict[str, Any]] = []
            if infer is not None:
                if oracle:
                    # the true situation as hard evidence; the perception's hard evidence
                    # (the previous behavior) is exact already, its soft evidence is dropped
                    evidence = Evidence(hard={**percept.evidence.hard, **tracker.states(situation)})
                else:
                    evidence = percept.evidence
                posteriors = infer(filter_evidence(evidence))
                bias, bias_report = compute_bias(model, posteriors, xi, module_names)  # type: ignore[arg-type]
            if network_step is not None:
                record = network_step(percept.propositions, bias)
                selected = record.selected
            else:
                record, selected = None, drive
            if selected is not None:
                if starts_avoidance(selected, running, percept.propositions):
                    avoidances += 1
                if selected != running:
                    if running is not None:
                        behaviors[running].on_deselected()
                    behaviors[selected].on_selected()
                running = selected
            if running is not None:
                command = behaviors[running].command(readings, max_speed)
                previous_behavior = behavior_of[running]
                counts[running] += 1
            selections.append(selected)
            before = obs.robot
            obs, events = world_step(command)
            tick += 1
            robot = obs.robot
            rx, ry = robot.x, robot.y
            path += hypot(rx - before.x, ry - before.y)
            for name, pose in obs.obstacles.items():
                d = hypot(rx - pose.x, ry - pose.y) - r_robot - radii.get(name, 0.035)
                if d < min_clear:
                    min_clear = d
            if events:
                robot_events = [e for e in events if e.body == "robot"]
                events_all.extend(events)
            else:
                robot_events = events
            if trace or on_tick is not None:
                row = {
                    "tick": tick - 1,
                    "time": obs.time,
                    "pose": [obs.robot.x, obs.robot.y, obs.robot.heading],
                    "obstacles": {n: [p.x, p.y, p.heading] for n, p in obs.obstacles.items()},
                    "readings": {n: _vec(r) for n, r in readings.items()},
                    "propositions": sorted(percept.propositions),
                    "evidence": {
                        "hard": dict(percept.evidence.hard),
                        "soft": {k: _vec(v) for k, v in percept.evidence.soft.items()},
                    },
                    "posteriors": None if posteriors is None else {k: _vec(v) for k, v in posteriors.items()},
                    "bias": bias,
                    "effects": bias_report,
                    "record": None if record is None else record.to_json(),
                    "selected": selected,
                    "running": running,
                    "command": [command.left, command.right],
                    "events": [{"kind": e.kind, "body": e.body, "other": e.other} for e in events],
                }
                if truth:
                    row["truth"] = situation.to_json()
                if trace:
                    rows.append(row)
                if on_tick is not None:
                    on_tick(row)
            if tracker is not None:
                situation = tracker.update(obs)
            done = False
            for e in robot_events:
                if e.kind == "collision":
                    outcome, collided_with, done = "collision", e.other, True
                    break
            if not done and any(e.kind == "goal" for e in robot_events):
                outcome, done = "success", True
            if not done and (any(e.kind == "timeout" for e in robot_events) or obs.time >= time_limit
                             or tick >= max_ticks):
                outcome, done = "timeout", True
            if done:
                break
        summary = {
            "scenario": s.name,
            "seed": int(seed),
            "arm": self.arm,
            "world": s.world,
            "engine": s.controller.engine if self.engine is not None else None,
            "outcome": outcome,
            "collided_with": collided_with,
            "ticks": tick,
            "time_s": round(float(obs.time), 6),
            "path_length_m": round(path, 6),
            "min_clearance_m": None if math.isinf(min_clear) else round(min_clear, 6),
            "avoidances": avoidances,
            "behaviors": dict(sorted(counts.items())),
        }
        return EpisodeResult(summary, rows, events_all)


def _check_expected_modules(scenario: Scenario, spec: Any) -> None:
    """``expect.behaviors_present`` / ``behaviors_absent`` name modules of the network: a
    typo would pass (or fail) vacuously."""
    if scenario.expect is None:
        return
    names = spec.module_names
    for key in ("behaviors_present", "behaviors_absent"):
        for i, name in enumerate(getattr(scenario.expect, key)):
            if name not in names:
                raise UnknownNameError(f"module (of {spec.source})", name, names, file=scenario.source,
                                       key_path=["expect", key, i])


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
