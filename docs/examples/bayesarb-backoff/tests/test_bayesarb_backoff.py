"""Tests of the bayesarb-backoff example plugin (run by bayesarb's `make test` too).

The module name is unique (``test_bayesarb_backoff``) so it never clashes with the tests
of the package that installs it.
"""

from __future__ import annotations

import importlib.metadata as md
import math
from collections.abc import Mapping
from pathlib import Path
from typing import Any

import numpy as np
import pytest

import bayesarb_backoff
from bayesarb.bayesnet import Evidence
from bayesarb.interfaces import MotorCommand, Percept, Perception, Pose
from bayesarb.plugins import PluginHost, reset_host
from bayesarb_backoff import BackOff, BumperPerception, BumperSensor

HERE = Path(__file__).resolve().parent.parent
SCENARIO = HERE / "scenarios" / "backoff.yaml"
WHEEL_DISTANCE = 0.053


def heading_rate(cmd: MotorCommand) -> float:
    return (cmd.right - cmd.left) / WHEEL_DISTANCE


class WallWorld:
    """A stub world with one wall at y = 0: rays report their distance to it."""

    def __init__(self, pose: Pose) -> None:
        self.robot_pose = pose

    def ray_distances(self, origins: np.ndarray, angles: np.ndarray, max_range: float,
                      exclude: str = "robot") -> np.ndarray:
        out = np.full(len(angles), np.inf)
        for k, ((x, y), a) in enumerate(zip(origins, angles)):
            dy = math.sin(a)
            if dy < 0:
                d = y / -dy
                if d <= max_range:
                    out[k] = d
        return out


def test_registers_its_items_through_the_hooks() -> None:
    host = PluginHost(autoload=False)
    host.register_plugin(bayesarb_backoff, "backoff", distribution="bayesarb-backoff")
    assert host.problems == []
    assert host.get("behavior", "back_off").factory is BackOff
    assert host.get("sensor", "bumper").factory is BumperSensor
    assert host.get("perception", "khepera-bumper").plugin == "backoff"


def test_the_entry_point_is_installed() -> None:
    eps = {ep.name: ep for ep in md.entry_points(group="bayesarb")}
    assert "backoff" in eps, "pip install -e docs/examples/bayesarb-backoff"
    assert eps["backoff"].load() is bayesarb_backoff


@pytest.mark.parametrize("side, bumper, ir", [
    ("left", [1.0, 0.0], None),
    ("right", [0.0, 1.0], None),
    ("left", [1.0, 1.0], [900, 800, 100, 0, 0, 0, 0, 0]),
    ("right", [1.0, 1.0], [0, 0, 100, 300, 900, 900, 0, 0]),
])
def test_back_off_reverses_then_turns_away_from_the_contact(side: str, bumper: list[float],
                                                             ir: list[float] | None) -> None:
    contact: dict[str, Any] = {"bumper": np.array(bumper)}
    if ir is not None:
        contact["ir"] = np.array(ir, dtype=float)
    free = {"bumper": np.zeros(2)}
    assert BackOff.contact_side(contact) == side
    b = BackOff(reverse=0.6, turn=0.2, reverse_ticks=3)
    cmds = [b.command(contact, 0.1)] + [b.command(free, 0.1) for _ in range(5)]
    for cmd in cmds[:3]:  # straight back
        assert cmd.left == cmd.right == pytest.approx(-0.06)
    for cmd in cmds[3:]:  # back along an arc, front away from the contact (clockwise for the left)
        assert (cmd.left + cmd.right) / 2 == pytest.approx(-0.06)
        assert (heading_rate(cmd) < 0) == (side == "left")
        assert abs(cmd.right - cmd.left) == pytest.approx(0.04)
    # a new contact starts the manoeuvre again
    assert b.command(contact, 0.1).left < 0 and b.command(free, 0.1).left < 0


def test_bumper_closes_only_within_its_reach() -> None:
    sensor = BumperSensor(reach=0.015, body_radius=0.035)
    rng = np.random.default_rng(0)
    facing_wall = -math.pi / 2
    # the bumpers sit at ±30° from the heading: skin-to-wall distance along them is
    # (y - r cos 30°) / cos 30°
    c = math.cos(math.radians(30))
    y_touch = 0.035 * c + 0.010 * c  # 10 mm along the ray: closed
    y_free = 0.035 * c + 0.020 * c   # 20 mm: open
    assert sensor.read(WallWorld(Pose(0.5, y_touch, facing_wall)), rng).tolist() == [1.0, 1.0]
    assert sensor.read(WallWorld(Pose(0.5, y_free, facing_wall)), rng).tolist() == [0.0, 0.0]
    # turned 30° anticlockwise, the right bumper points straight at the wall (12 mm away)
    # and the left one at 30° below the horizontal from y = 0.047 - 0.0175 (59 mm away)
    pose = Pose(0.5, 0.035 + 0.012, facing_wall + math.radians(30))
    assert sensor.read(WallWorld(pose), rng).tolist() == [0.0, 1.0]
    with pytest.raises(ValueError):
        BumperSensor(reach=0)


class _Base(Perception):
    name = "khepera"
    sensors = ("ir", "light")

    def perceive(self, readings: Mapping[str, np.ndarray], previous_behavior: str | None) -> Percept:
        return Percept(frozenset({"nothing", "shade_area"}), Evidence(soft={"distance_of_obstacles": [1.0, 1.0]}))


class _BasePlugin:
    @bayesarb_backoff.bayesarb.hookimpl
    def bayesarb_register_perceptions(self, register: Any) -> None:
        register("khepera", _Base)


@pytest.fixture
def host_with_base():
    host = PluginHost(autoload=False)
    host.register_plugin(_BasePlugin(), "base")
    host.register_plugin(bayesarb_backoff, "backoff")
    reset_host(host)
    yield host
    reset_host(None)


def test_perception_adds_bump_propositions(host_with_base: PluginHost) -> None:
    p = host_with_base.create("perception", "khepera-bumper")
    assert isinstance(p, BumperPerception)
    free = p.perceive({"ir": np.zeros(8), "light": np.zeros(8), "bumper": np.zeros(2)}, None)
    assert free.propositions == {"nothing", "shade_area"}
    hit = p.perceive({"ir": np.zeros(8), "light": np.zeros(8), "bumper": np.array([0.0, 1.0])}, None)
    assert hit.propositions == {"bumped", "bumped_right", "shade_area"}
    assert dict(hit.evidence.soft) == {"distance_of_obstacles": [1.0, 1.0]}


def test_the_example_scenario_and_networks_load() -> None:
    from bayesarb.bayesnet import load_bayesnet
    from bayesarb.behaviornet import load_behavior_network
    from bayesarb.scenario import load_scenario

    s = load_scenario(SCENARIO)
    assert s.controller.perception == "khepera-bumper"
    spec = load_behavior_network(s.controller.behavior_network,
                                 behaviors=["back_off", "follow_light", "go_straight", "turn_left", "turn_right"])
    assert spec.module("back_off").preconditions == ("bumped",)
    model = load_bayesnet(s.controller.bayesian_network)
    assert model.effects[0].behaviors["yes"] == "back_off"
