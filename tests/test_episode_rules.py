"""The core's episode rules, the robot kit's avoidance terms, and the tick's typed record,
checked by hand."""

from __future__ import annotations

import pytest

from bayesarb.control import Controller, StepResult
from bayesarb.episode import EpisodeRules
from bayesarb.interfaces import Event, MotorCommand, Observation, Pose
from bayesarb.kit import NO_TERMS, RobotTerms
from bayesarb.scenario import load_scenario


@pytest.fixture
def rules():
    s = load_scenario("scenarios/paper.yaml").with_overrides(time_limit=20.0)  # goal (0.9, 0.9) r 0.12
    assert (s.goal.x, s.goal.y, s.goal.radius, s.time_limit, s.control_step) == (0.9, 0.9, 0.12, 20.0, 0.1)
    return EpisodeRules(s)


def obs(x: float, y: float, time: float) -> Observation:
    return Observation(time, Pose(x, y, 0.0))


def test_nothing_happens_far_from_the_goal_before_the_limit(rules) -> None:
    v = rules.judge(10, obs(0.1, 0.1, 1.0), [])
    assert v.outcome is None and v.events == []


def test_the_goal_is_the_lit_disc_edge_included(rules) -> None:
    edge = 0.9 - 0.12
    v = rules.judge(10, obs(edge, 0.9, 1.0), [])
    assert v.outcome == "success" and [e.kind for e in v.events] == ["goal"]
    assert v.events[0].detail["distance"] == pytest.approx(0.12)
    assert rules.judge(10, obs(edge - 1e-6, 0.9, 1.0), []).outcome is None


def test_a_robot_collision_wins_over_the_goal_and_names_what_was_hit(rules) -> None:
    hit = Event("collision", 1.0, body="robot", other="robot:obstacle1")
    v = rules.judge(10, obs(0.9, 0.9, 1.0), [hit])
    assert v.outcome == "collision" and v.collided_with == "robot:obstacle1"
    assert [e.kind for e in v.events] == ["collision", "goal"]  # the trace lists both, as before


def test_an_obstacle_bumping_a_wall_does_not_end_the_episode(rules) -> None:
    bump = Event("collision", 1.0, body="obstacle1", other="wall:north")
    v = rules.judge(10, obs(0.1, 0.1, 1.0), [bump])
    assert v.outcome is None and v.events == [bump]


def test_the_time_limit_and_the_tick_cap(rules) -> None:
    v = rules.judge(200, obs(0.1, 0.1, 20.0 - 1e-12), [])
    assert v.outcome == "timeout" and [e.kind for e in v.events] == ["timeout"]
    assert rules.judge(199, obs(0.1, 0.1, 19.9), []).outcome is None
    # a world whose clock lags still ends after ceil(20 / 0.1) + 1 = 201 ticks
    assert rules.judge(201, obs(0.1, 0.1, 5.0), []).outcome == "timeout"
    assert rules.judge(200, obs(0.1, 0.1, 5.0), []).outcome is None


def test_a_worlds_own_goal_and_timeout_events_are_not_the_rule(rules) -> None:
    v = rules.judge(10, obs(0.1, 0.1, 1.0), [Event("goal", 1.0), Event("timeout", 1.0)])
    assert v.outcome is None and v.events == []


def test_the_avoidance_rule_is_the_kits() -> None:
    terms = RobotTerms.from_metadata({"avoidance_behaviors": "turn_left,turn_right",
                                      "obstacle_near_proposition": "near_obstacle"})
    assert terms.starts_avoidance("turn_left", "go_straight", {"near_obstacle"})
    assert terms.starts_avoidance("turn_right", None, {"near_obstacle", "x"})
    assert not terms.starts_avoidance("turn_left", "turn_left", {"near_obstacle"})  # already running
    assert not terms.starts_avoidance("turn_left", "go_straight", {"shade_area"})   # nothing near
    assert not terms.starts_avoidance("go_straight", "turn_left", {"near_obstacle"})
    assert not NO_TERMS.starts_avoidance("turn_left", None, {"near_obstacle"})
    assert RobotTerms.from_json(terms.to_json()) == terms


def test_the_controller_states_the_rule_in_its_own_module_names() -> None:
    s = load_scenario("scenarios/paper.yaml")
    for drive, modules in [("turn_left", {"turn_left"}), ("go_straight", set())]:
        c = Controller(s, arm="solo", bias="off", drive=drive)
        assert c.avoidance.avoidance_behaviors == modules and c.avoidance.obstacle_near == "near_obstacle"
        c.close()
    c = Controller(s, arm="baseline")
    assert c.avoidance.avoidance_behaviors == {"turn_left", "turn_right"}
    c.close()


def test_step_returns_a_typed_record_and_the_run_is_the_steps() -> None:
    s = load_scenario("scenarios/paper.yaml")
    c = Controller(s, arm="proposed")
    try:
        episode = c.start(2005)
        steps = [episode.step()]
        while steps[-1].outcome is None:
            steps.append(episode.step())
        assert all(isinstance(x, StepResult) for x in steps)
        assert [x.tick for x in steps] == list(range(len(steps)))
        run = c.run(2005)
        assert run.summary["ticks"] == len(steps) and run.summary["outcome"] == steps[-1].outcome
        assert run.summary["avoidances"] == sum(x.starts_avoidance for x in steps)
        # the command a behavior sent is the one the world received: the robot moved
        assert any(x.command != MotorCommand(0.0, 0.0) for x in steps)
    finally:
        c.close()
