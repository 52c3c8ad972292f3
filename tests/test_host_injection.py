"""A run resolves every plugin on the host it was built with, never on the process's
default host: a motion and a behavior registered only on a custom host work end to end
through the real kinematic world and the Khepera kit."""

from __future__ import annotations

import math

import pytest
import yaml

import bayesarb
import bayesarb_exact
import bayesarb_khepera
import bayesarb_kinematic
import bayesarb_maes
from bayesarb.control import Controller
from bayesarb.errors import UnknownNameError
from bayesarb.interfaces import Behavior, Motion, MotorCommand
from bayesarb.plugins import PluginHost, get_host
from bayesarb.scenario import load_scenario

CREEP = 0.02  # m/s, both wheels


class Parked(Motion):
    """An obstacle that never moves."""

    name = "parked"

    def __init__(self, speed: float = 0.0) -> None:
        self.speed = speed

    def reset(self, rng) -> None:
        pass

    def command(self, pose, world, time) -> MotorCommand:
        return MotorCommand(0.0, 0.0)


class Creep(Behavior):
    """Straight ahead at CREEP m/s."""

    name = "creep"

    def command(self, readings, max_speed) -> MotorCommand:
        return MotorCommand(CREEP, CREEP)


class OnlyHere:
    @bayesarb.hookimpl
    def bayesarb_register_motions(self, register):
        register("parked", Parked)

    @bayesarb.hookimpl
    def bayesarb_register_behaviors(self, register):
        register("creep", Creep)


@pytest.fixture
def custom() -> PluginHost:
    host = PluginHost(autoload=False)
    for name, module in [("kinematic", bayesarb_kinematic), ("khepera", bayesarb_khepera), ("maes", bayesarb_maes),
                         ("exact", bayesarb_exact)]:
        host.register_plugin(module, name)
    host.register_plugin(OnlyHere(), "only-here")
    assert not host.problems
    return host


@pytest.fixture
def scenario(tmp_path):
    doc = yaml.safe_load(open("scenarios/paper.yaml", encoding="utf-8"))
    for spec in doc["moving_obstacles"]:
        spec["motion"] = "parked"
    base = (tmp_path / "s.yaml")
    # the networks stay the packaged ones
    doc["controller"]["behavior_network"] = str(load_scenario("scenarios/paper.yaml").controller.behavior_network)
    doc["controller"]["bayesian_network"] = str(load_scenario("scenarios/paper.yaml").controller.bayesian_network)
    doc["time_limit"] = 2.0
    base.write_text(yaml.safe_dump(doc))
    return load_scenario(base)


def test_the_default_host_knows_neither_item() -> None:
    with pytest.raises(UnknownNameError):
        get_host().get("motion", "parked")
    with pytest.raises(UnknownNameError):
        get_host().get("behavior", "creep")


def test_a_motion_and_a_behavior_only_on_a_custom_host_run_end_to_end(custom, scenario) -> None:
    controller = Controller(scenario, arm="creep", host=custom, bias="off", drive="creep")
    try:
        result = controller.run(5, trace=True)
    finally:
        controller.close()
    rows = result.trace
    assert result.summary["behaviors"] == {"creep": len(rows)}
    # the parked obstacles never move
    first = rows[0]["obstacles"]
    assert len(first) == 2 and all(r["obstacles"] == first for r in rows)
    # the robot creeps straight: CREEP * dt per tick, the heading unchanged (or it hit something)
    dt = scenario.control_step
    for a, b in zip(rows, rows[1:]):
        step = math.hypot(b["pose"][0] - a["pose"][0], b["pose"][1] - a["pose"][1])
        if not b["events"]:
            assert step == pytest.approx(CREEP * dt, abs=1e-9)
            assert b["pose"][2] == pytest.approx(a["pose"][2], abs=1e-12)


def test_the_behavior_network_resolves_its_behaviors_on_the_custom_host(custom, scenario, tmp_path) -> None:
    # the paper network with go_straight running the custom host's creep
    net = yaml.safe_load(open(scenario.controller.behavior_network, encoding="utf-8"))
    for m in net["modules"]:
        if m["name"] == "go_straight":
            m["behavior"] = "creep"
    (tmp_path / "bn.yaml").write_text(yaml.safe_dump(net))
    # the Bayesian network's previous_behavior node gets a state for creep (read as "none")
    (tmp_path / "bayes.yaml").write_text(yaml.safe_dump({
        "extends": str(scenario.controller.bayesian_network),
        "add_states": {"previous_behavior": {"creep": "none"}}}))
    changed = scenario.with_overrides(**{"controller.behavior_network": str(tmp_path / "bn.yaml"),
                                         "controller.bayesian_network": str(tmp_path / "bayes.yaml"),
                                         "controller.perception_params": {"behaviors": ["creep"]}})
    controller = Controller(changed, arm="baseline", host=custom)
    try:
        assert type(controller.behaviors["go_straight"]) is Creep
        ran = controller.run(5, trace=True).trace
        # whenever go_straight runs, the robot creeps (straight, CREEP * dt per tick)
        creeping = [(a, b) for a, b in zip(ran, ran[1:]) if b["running"] == "go_straight" and not b["events"]]
        for a, b in creeping:
            step = math.hypot(b["pose"][0] - a["pose"][0], b["pose"][1] - a["pose"][1])
            assert step == pytest.approx(CREEP * scenario.control_step, abs=1e-9)
    finally:
        controller.close()
    # the default host cannot build it: it knows neither the motion nor the behavior
    with pytest.raises(UnknownNameError, match="unknown motion 'parked'"):
        Controller(changed, arm="baseline")
    with pytest.raises(Exception, match="unknown behavior 'creep'"):
        Controller(changed.with_overrides(moving_obstacles=[]), arm="baseline")
