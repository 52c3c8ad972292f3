"""The khepera-evade perception and the evade behavior (bayesarb_khepera.evading)
against hand-made scenes: IR readings ray-cast one ray at a time as the world casts
them (test_escape_lookahead._ir), and predicted gaps integrated independently."""

from __future__ import annotations

import math

import numpy as np
import pytest
from test_escape_lookahead import _ir

from bayesarb.interfaces import MotorCommand, Percept
from bayesarb.bayesnet import Evidence
from bayesarb_khepera.evading import CONTACT, NO_CONTACT, Evade, make_evading_perception

CONTACT_DISTANCE = 0.07  # two Khepera-sized discs touch


def _perception():
    return make_evading_perception(arena=[1.0, 1.0], behaviors=["evade"], near_threshold=120,
                                   near_sensors=[1, 2, 3, 4])


def _closest(left: float, right: float, robot: tuple[float, float, float], body: tuple[float, float],
             velocity: tuple[float, float], seconds: float = 1.0, substeps: int = 1000) -> float:
    """The smallest distance between the robot under wheels (left, right) and a body at
    constant velocity over ``seconds``, by fine Euler steps (an independent integration)."""
    x, y, h = robot
    v, w = 0.5 * (left + right), (right - left) / 0.053
    dt = seconds / substeps
    best = math.inf
    for k in range(1, substeps + 1):
        h += w * dt
        x += v * math.cos(h) * dt
        y += v * math.sin(h) * dt
        best = min(best, math.hypot(x - body[0] - velocity[0] * k * dt, y - body[1] - velocity[1] * k * dt))
    return best


def test_evade_issues_the_perceptions_command_clipped_and_stops_without_one():
    b = Evade()
    evidence = Evidence(hard={}, soft={})
    assert b.command({}, 0.1, percept=Percept(frozenset(), evidence, {"evade": (0.05, -0.2)})) == \
        MotorCommand(0.05, -0.1)
    assert b.command({}, 0.1, percept=Percept(frozenset(), evidence)) == MotorCommand(0.0, 0.0)
    assert b.command({}, 0.1) == MotorCommand(0.0, 0.0)


@pytest.mark.parametrize("seed", [1, 2, 3])
def test_a_robot_closing_in_at_the_flank_is_predicted_and_evaded(seed):
    """A disc driving at 0.05 m/s straight at the standing robot's left flank: no contact
    is predicted before it is seen; once the filter has it, contact_predicted replaces
    nothing / near_obstacle, and the escape command keeps the robot farther from it over
    the next second than standing still would (checked by an independent integration
    against the disc's true motion)."""
    rng = np.random.default_rng(seed)
    p = _perception()
    p.reset()
    robot, velocity = (0.5, 0.5, 0.0), (0.0, -0.05)
    first = None
    for k in range(40):
        disc = (0.5, 0.62 + velocity[1] * 0.1 * k)
        if math.dist(disc, robot[:2]) <= CONTACT_DISTANCE:
            break
        percept = p.perceive({"ir": _ir(robot, disc, rng), "light": np.full(8, 500.0), "odometry": np.array(robot)},
                             "follow_light", command=MotorCommand(0.0, 0.0))
        if CONTACT in percept.propositions:
            assert not {"nothing", "near_obstacle", NO_CONTACT} & percept.propositions
            left, right = percept.estimates["evade"]
            assert _closest(left, right, robot, disc, velocity) > _closest(0.0, 0.0, robot, disc, velocity)
            first = k if first is None else first
        else:
            assert NO_CONTACT in percept.propositions and "evade" not in percept.estimates
    assert first is not None, "the contact was never predicted"
    gap_then = math.dist((0.5, 0.62 + velocity[1] * 0.1 * first), robot[:2]) - CONTACT_DISTANCE
    # predicted more than two ticks of closing (5 mm each) before contact: the IR sensors
    # see it from about 35 mm, and a track is used from its third tick
    assert gap_then > 0.01, gap_then


def test_a_standing_body_at_the_flank_is_never_evaded():
    rng = np.random.default_rng(4)
    p = _perception()
    p.reset()
    robot = (0.5, 0.5, 0.0)
    for _ in range(30):
        percept = p.perceive({"ir": _ir(robot, (0.5, 0.585), rng), "light": np.full(8, 500.0),
                              "odometry": np.array(robot)}, "follow_light", command=MotorCommand(0.0, 0.0))
        assert CONTACT not in percept.propositions and "evade" not in percept.estimates


def test_the_same_readings_give_the_same_estimates_after_a_reset():
    """The filter's random numbers restart from tracking_seed at every episode."""
    p = _perception()
    robot, velocity = (0.5, 0.5, 0.0), (0.0, -0.05)
    rows = [_ir(robot, (0.5, 0.62 + velocity[1] * 0.1 * k), np.random.default_rng(k)) for k in range(9)]
    runs = []
    for _ in range(2):
        p.reset()
        runs.append([p.perceive({"ir": ir, "light": np.full(8, 500.0), "odometry": np.array(robot)}, "follow_light",
                                command=MotorCommand(0.0, 0.0)).estimates.get("evade") for ir in rows])
    assert runs[0] == runs[1] and any(c is not None for c in runs[0])


@pytest.mark.parametrize("params, key", [({"arena": [1.0]}, "arena"), ({"walls": [[0, 0, 1]]}, "walls"),
                                         ({"horizon": 0}, "horizon"), ({"particles": 3}, "particles"),
                                         ({"flank_deg": 200}, "flank_deg")])
def test_bad_parameters_are_refused_by_name(params, key):
    with pytest.raises(Exception, match=key):
        make_evading_perception(**params)


def test_without_tracking_no_contact_is_ever_predicted():
    """tracking false (the motion arm's setting for IR sensing the filter does not model):
    the robot closing in of the flank test is never evaded."""
    rng = np.random.default_rng(1)
    p = make_evading_perception(arena=[1.0, 1.0], behaviors=["evade"], tracking=False)
    p.reset()
    robot = (0.5, 0.5, 0.0)
    for k in range(20):
        percept = p.perceive({"ir": _ir(robot, (0.5, 0.62 - 0.005 * k), rng), "light": np.full(8, 500.0),
                              "odometry": np.array(robot)}, "follow_light", command=MotorCommand(0.0, 0.0))
        assert NO_CONTACT in percept.propositions and CONTACT not in percept.propositions
        assert percept.estimates == {}
