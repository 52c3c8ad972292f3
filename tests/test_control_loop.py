"""The control loop (DESIGN §3) on throwaway plugins: β reaches the behavior network only
in the proposed arm, the running behavior keeps running when nothing is selected, the
outcome follows the world's events, and the same seed gives the same trace."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest
import yaml

import bayesarb
from bayesarb.bayesnet import Evidence
from bayesarb.control import Controller, run_episode
from bayesarb.errors import ScenarioError, UnknownNameError
from bayesarb.interfaces import (Behavior, BehaviorNetwork, Event, InferenceEngine, MotorCommand, Observation,
                                 Percept, Perception, Pose, RobotBlindRays, Sensor, TickRecord, World)
import bayesarb_arms
from bayesarb.plugins import PluginHost
from bayesarb.scenario import SensorSpec, load_scenario


class LineWorld(World):
    """The robot moves along x at the mean wheel speed; a wall at x = 1, the goal at x >= 0.9."""

    name = "line"

    def __init__(self, scenario) -> None:
        self.s = scenario
        self.dt = scenario.control_step

    def reset(self, seed: int) -> Observation:
        self.x, self.t = 0.1, 0.0
        return self._obs()

    def _obs(self) -> Observation:
        return Observation(self.t, Pose(self.x, 0.5, 0.0), {"ghost": Pose(self.x + 0.5, 0.5, 0.0)})

    def step(self, command: MotorCommand):
        self.t = round(self.t + self.dt, 9)
        self.x += (command.left + command.right) / 2 * self.dt
        events = []
        if self.x >= 0.9 and self.s.goal.x < 1:
            events.append(Event("goal", self.t))
        if self.x >= 0.95:
            events.insert(0, Event("collision", self.t, other="wall:east"))
        return self._obs(), events

    def ray_distances(self, origins, angles, max_range, exclude="robot"):
        return np.full(len(angles), np.inf)

    def light_intensity(self, points, angles):
        return np.zeros(len(angles))

    @property
    def robot_pose(self) -> Pose:
        return Pose(self.x, 0.5, 0.0)


class Position(Sensor):
    name = "position"
    size = 1

    def __init__(self, noise: float = 0.0) -> None:
        self.noise = noise

    def read(self, world, rng):
        return np.array([world.robot_pose.x + rng.uniform(-self.noise, self.noise)])


class FakePerception(Perception):
    name = "fake"
    sensors = ("position",)

    def perceive(self, readings, previous_behavior):
        x = float(readings["position"][0])
        return Percept(frozenset({"go"}), Evidence(soft={"hurry": [x, 1 - x], "unmodelled": [1, 1]}))


class ArgmaxNet(BehaviorNetwork):
    """Selects the module with the largest bias; with no bias, selects nothing after tick 0."""

    name = "argmax"

    def reset(self) -> None:
        self.tick = 0
        self.biases = []

    def step(self, state, bias=None):
        bias = dict(bias or {})
        self.biases.append(bias)
        names = self.module_names
        selected = None
        if any(bias.values()):
            selected = max(names, key=lambda n: (bias.get(n, 0.0), n))
        elif self.tick == 0:
            selected = "slow"
        rec = TickRecord(self.tick, {n: bias.get(n, 0.0) for n in names}, {n: {} for n in names},
                         {n: True for n in names}, 1.0, selected)
        self.tick += 1
        return rec


class Slow(Behavior):
    name = "slow"

    def command(self, readings, max_speed):
        return MotorCommand(0.02, 0.02)


class Fast(Behavior):
    name = "fast"

    def command(self, readings, max_speed):
        return MotorCommand(max_speed, max_speed)


class EchoEngine(InferenceEngine):
    """Posteriors = normalised soft evidence (the fake network has independent roots)."""

    name = "echo"

    def posteriors(self, evidence=None):
        hard, soft = self.model.encode_evidence(evidence)
        out = {}
        for n in self.model.nodes:
            v = soft.get(n.name, np.asarray(n.cpt, dtype=float))
            out[n.name] = v / v.sum()
        return out


class FakePlugin:
    @bayesarb.hookimpl
    def bayesarb_register_worlds(self, register):
        register("line", LineWorld)

    @bayesarb.hookimpl
    def bayesarb_register_sensors(self, register):
        register("position", Position)

    @bayesarb.hookimpl
    def bayesarb_register_perceptions(self, register):
        register("fake", FakePerception)

    @bayesarb.hookimpl
    def bayesarb_register_dynamics(self, register):
        register("argmax", ArgmaxNet)

    @bayesarb.hookimpl
    def bayesarb_register_behaviors(self, register):
        register("slow", Slow)
        register("fast", Fast)

    @bayesarb.hookimpl
    def bayesarb_register_engines(self, register):
        register("echo", EchoEngine)


@pytest.fixture
def host() -> PluginHost:
    h = PluginHost(autoload=False)
    h.register_plugin(FakePlugin(), "fake-plugin")
    h.register_plugin(bayesarb_arms, "arms")  # the paper's arms are an ordinary plugin
    assert not h.problems
    return h


@pytest.fixture
def scenario(tmp_path: Path):
    (tmp_path / "bn.yaml").write_text(yaml.safe_dump({
        "name": "two",
        "parameters": {"phi": 20, "gamma": 70, "delta": 50, "pi": 20, "theta": 45, "xi": 7},
        "goals": {"arrive": 1.0},
        "modules": [
            {"name": "slow", "preconditions": ["go"], "add": ["arrive"]},
            {"name": "fast", "preconditions": ["go"], "add": ["arrive"]},
        ],
    }))
    (tmp_path / "bayes.yaml").write_text(yaml.safe_dump({
        "name": "hurry",
        "nodes": [{"name": "hurry", "states": ["yes", "no"], "cpt": [0.5, 0.5]}],
        "effects": [{"node": "hurry", "behaviors": {"yes": "fast"}}],
    }))
    (tmp_path / "s.yaml").write_text(yaml.safe_dump({
        "name": "line", "world": "line", "seed": 3, "time_limit": 30, "noise": 0.0,
        "goal": {"x": 0.9, "y": 0.5, "radius": 0.05},
        "robot": {"start": {"x": 0.1, "y": 0.5}, "max_speed": 0.1},
        "controller": {"behavior_network": "bn.yaml", "bayesian_network": "bayes.yaml", "engine": "echo",
                       "dynamics": "argmax", "perception": "fake"},
    }))
    return load_scenario(tmp_path / "s.yaml")


def test_baseline_keeps_the_running_behavior_when_nothing_is_selected(host, scenario) -> None:
    # tick 0 selects "slow" (0.02 m/s); nothing is selected afterwards, so "slow" keeps running:
    # 0.8 m at 0.02 m/s is 40 s > the 30 s limit -> time-out, with "slow" on every tick
    res = run_episode(scenario, arm="baseline", host=host, trace=True)
    assert res.summary["outcome"] == "timeout"
    assert res.summary["behaviors"] == {"slow": res.summary["ticks"]}
    assert res.summary["ticks"] == 300
    assert all(row["posteriors"] is None and row["bias"] == {} for row in res.trace)
    assert math.isclose(res.summary["path_length_m"], 300 * 0.02 * 0.1, rel_tol=1e-9)


def test_proposed_arm_passes_xi_to_the_module_of_the_most_probable_state(host, scenario) -> None:
    # P(hurry = yes) = x < 0.5 at the start, so the effect points at no module ("no" is unmapped);
    # once x > 0.5, "fast" gets ξ = 7 and wins; the robot then reaches the goal at x >= 0.9.
    c = Controller(scenario, arm="proposed", host=host)
    res = c.run(3, trace=True)
    assert res.summary["outcome"] == "success"
    for row in res.trace:
        x_read = row["readings"]["position"][0]
        if abs(x_read - 0.5) < 1e-5:  # the trace rounds readings to 6 decimals
            continue
        expect = {"slow": 0.0, "fast": 7.0} if x_read > 0.5 else {"slow": 0.0, "fast": 0.0}
        assert row["bias"] == expect
        assert row["posteriors"]["hurry"] == pytest.approx([x_read, 1 - x_read], abs=1e-6)
    assert c.network.biases[-1] == {"slow": 0.0, "fast": 7.0}
    # evidence on a node the network does not model is dropped, not an error
    assert "unmodelled" not in res.trace[0]["posteriors"]


def test_collision_ends_the_episode_and_names_what_was_hit(host, scenario) -> None:
    s = scenario.with_overrides(goal=scenario.goal.model_copy(update={"x": 1.0}))
    res = run_episode(s, arm="proposed", host=host)
    assert res.summary["outcome"] == "collision"
    assert res.summary["collided_with"] == "wall:east"


def test_same_seed_same_trace(host, scenario) -> None:
    s = scenario.with_overrides(noise=0.05)
    a = run_episode(s, seed=9, arm="proposed", host=host, trace=True)
    b = run_episode(s, seed=9, arm="proposed", host=host, trace=True)
    c = run_episode(s, seed=10, arm="proposed", host=host, trace=True)
    assert a.trace == b.trace and a.summary == b.summary
    assert a.trace != c.trace


def test_unknown_dynamics_is_reported_with_a_suggestion(host, scenario) -> None:
    s = scenario.with_overrides(**{"controller.dynamics": "argmx"})
    with pytest.raises(UnknownNameError) as info:
        Controller(s, host=host)
    assert "did you mean 'argmax'" in str(info.value)
    assert "controller.dynamics" in str(info.value)



class Sonar(Sensor):
    """A sensor that needs rays blind to robots (a capability LineWorld lacks)."""

    name = "sonar"
    size = 1
    requires = (RobotBlindRays,)

    def __init__(self, noise: float = 0.0) -> None:
        self.noise = noise

    def read(self, world, rng):
        return np.array([float(world.static_ray_distances(np.zeros((1, 2)), np.zeros(1), 0.1)[0])])


class MotionAwarePerception(FakePerception):
    """Records the command it is handed each tick (``receives_command``)."""

    name = "motion-aware"
    receives_command = True

    def reset(self) -> None:
        self.commands = []

    def perceive(self, readings, previous_behavior, command=None):
        self.commands.append(command)
        return super().perceive(readings, previous_behavior)


class MorePlugin:
    @bayesarb.hookimpl
    def bayesarb_register_sensors(self, register):
        register("sonar", Sonar)

    @bayesarb.hookimpl
    def bayesarb_register_perceptions(self, register):
        register("motion-aware", MotionAwarePerception)


def test_a_world_without_a_capability_a_sensor_requires_is_refused_when_built(host, scenario) -> None:
    host.register_plugin(MorePlugin(), "more")
    s = scenario.model_copy(update={"sensors": {"sonar": SensorSpec()}})
    c = Controller(s, arm="baseline", host=host)
    try:
        with pytest.raises(ScenarioError, match="sensor 'sonar' needs a world with RobotBlindRays; world 'line'") as info:
            c.run(0)
        assert info.value.key_path == "world" and info.value.exit_code == 2
    finally:
        c.close()


def test_a_perception_that_asks_gets_the_previous_motor_command(host, scenario) -> None:
    host.register_plugin(MorePlugin(), "more")
    s = scenario.with_overrides(**{"controller.perception": "motion-aware"})
    c = Controller(s, arm="baseline", host=host)
    try:
        res = c.run(0, trace=True)
        commands = c.perception.commands
        # standing still before the first command; then each tick the command sent the tick before
        assert commands[0] == MotorCommand(0.0, 0.0)
        assert [[m.left, m.right] for m in commands[1:]] == [r["command"] for r in res.trace[:-1]]
        assert commands[1] == MotorCommand(0.02, 0.02)  # "slow" runs from tick 0
    finally:
        c.close()
