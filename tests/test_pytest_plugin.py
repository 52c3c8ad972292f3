"""The pytest plugin (``bayesarb.pytest_plugin``), tested with ``pytester``.

The scenarios here run on throwaway plugins registered in a fixture: a "line world" in
which the robot drives along +x from a seeded start towards a goal line, past one
cylinder. Whether a seed collides follows from geometry alone (the start's distance to
the cylinder's axis), so every expected outcome is computed independently of the
control loop from :func:`bayesarb.scenario.sample_layout`.
"""

from __future__ import annotations

import math
import textwrap
from collections.abc import Mapping
from pathlib import Path
from typing import Any

import numpy as np
import pytest

import bayesarb
import bayesarb.behaviornet  # noqa: F401 - imported here, outside pytester's in-process runs:
import bayesarb.control  # noqa: F401 - pytester drops modules first imported during a run,
import bayesarb.expect  # noqa: F401 - and a second import would give other class objects
import bayesarb.fileio  # noqa: F401
import bayesarb.pytest_plugin  # noqa: F401
from bayesarb.experiment import trial_seeds
from bayesarb.interfaces import (
    Behavior,
    BehaviorNetwork,
    Event,
    InferenceEngine,
    MotorCommand,
    Observation,
    Percept,
    Perception,
    Pose,
    Sensor,
    TickRecord,
    World,
)
from bayesarb.bayesnet import Evidence
import bayesarb_arms
from bayesarb.plugins import PluginHost, reset_host
from bayesarb.scenario import scenario_from_dict, sample_layout

pytest_plugins = ["pytester"]

CYL_X, CYL_Y, CYL_R = 0.5, 0.5, 0.15
ROBOT_R = 0.035


# -- throwaway plugins ---------------------------------------------------------------


class LineWorld(World):
    name = "line"

    def __init__(self, scenario: Any) -> None:
        self.s = scenario
        self.dt = scenario.control_step

    def reset(self, seed: int) -> Observation:
        self.layout = sample_layout(self.s, seed)
        x, y, _ = self.layout.robot
        self.pose = Pose(x, y, 0.0)
        self.t = 0.0
        return Observation(self.t, self.pose)

    def step(self, command: MotorCommand) -> tuple[Observation, list[Event]]:
        x0 = self.pose.x
        x1 = x0 + 0.5 * (command.left + command.right) * self.dt
        self.t += self.dt
        self.pose = Pose(x1, self.pose.y, 0.0)
        events = []
        for c in self.layout.cylinders:
            # closest approach of the swept segment [x0, x1] to the cylinder axis
            nearest = min(max(c.x, x0), x1)
            if math.hypot(nearest - c.x, self.pose.y - c.y) < c.radius + ROBOT_R:
                events.append(Event("collision", self.t, "robot", f"cylinder:{c.name}"))
        if not events and x1 >= self.s.goal.x:
            # the goal line is a funnel: crossing it docks the robot on the goal, where the
            # control loop's episode rules see it arrive
            self.pose = Pose(self.s.goal.x, self.s.goal.y, 0.0)
        return Observation(self.t, self.pose), events

    def ray_distances(self, origins: np.ndarray, angles: np.ndarray, max_range: float,
                      exclude: str = "robot") -> np.ndarray:
        return np.full(len(angles), np.inf)

    def light_intensity(self, points: np.ndarray, angles: np.ndarray) -> np.ndarray:
        return np.zeros(len(angles))

    @property
    def robot_pose(self) -> Pose:
        return self.pose


class XSensor(Sensor):
    name = "xpos"
    size = 1

    def __init__(self, noise: float = 0.0, **params: Any) -> None:
        self.noise = noise

    def read(self, world: World, rng: np.random.Generator) -> np.ndarray:
        return np.array([world.robot_pose.x])


class AlwaysPerception(Perception):
    name = "always"
    sensors = ("xpos",)

    def perceive(self, readings: Mapping[str, np.ndarray], previous_behavior: str | None) -> Percept:
        return Percept(frozenset({"always"}), Evidence())


class Forward(Behavior):
    name = "forward"

    def command(self, readings: Mapping[str, np.ndarray], max_speed: float) -> MotorCommand:
        return MotorCommand(max_speed, max_speed)


class Stay(Behavior):
    name = "stay"

    def command(self, readings: Mapping[str, np.ndarray], max_speed: float) -> MotorCommand:
        return MotorCommand(0.0, 0.0)


class PickFirstOrBiased(BehaviorNetwork):
    """Selects the most biased executable module, else the first executable one."""

    name = "pick"

    def reset(self) -> None:
        self.tick = 0

    def step(self, state: Any, bias: Mapping[str, float] | None = None) -> TickRecord:
        bias = bias or {}
        names = [m.name for m in self.spec.modules if m.executable(state)]
        best = max(names, key=lambda n: bias.get(n, 0.0)) if names else None
        if best is not None and bias.get(best, 0.0) <= 0:
            best = names[0]
        self.tick += 1
        return TickRecord(self.tick, {n: 0.0 for n in self.module_names}, {}, {}, 1.0, best)


class PriorEngine(InferenceEngine):
    name = "prior"

    def posteriors(self, evidence: Any = None) -> dict[str, np.ndarray]:
        return {n.name: np.asarray(n.cpt, dtype=float) for n in self.model.nodes}


class FakePlugin:
    @bayesarb.hookimpl
    def bayesarb_register_worlds(self, register: Any) -> None:
        register("line", LineWorld)

    @bayesarb.hookimpl
    def bayesarb_register_sensors(self, register: Any) -> None:
        register("xpos", XSensor)

    @bayesarb.hookimpl
    def bayesarb_register_perceptions(self, register: Any) -> None:
        register("always", AlwaysPerception)

    @bayesarb.hookimpl
    def bayesarb_register_behaviors(self, register: Any) -> None:
        register("forward", Forward)
        register("stay", Stay)

    @bayesarb.hookimpl
    def bayesarb_register_dynamics(self, register: Any) -> None:
        register("pick", PickFirstOrBiased)

    @bayesarb.hookimpl
    def bayesarb_register_engines(self, register: Any) -> None:
        register("prior", PriorEngine)


@pytest.fixture
def fake_host():
    host = PluginHost(autoload=False)
    host.register_plugin(FakePlugin(), "fakes")
    host.register_plugin(bayesarb_arms, "arms")  # the paper's arms are an ordinary plugin
    assert host.problems == []
    reset_host(host)
    yield host
    reset_host(None)


# -- scenario files --------------------------------------------------------------------

BEHAVIOR_NET = """\
name: line
goals: {at_goal: 1.0}
modules:
  - {name: stay, preconditions: [always], add: [resting]}
  - {name: forward, preconditions: [always], add: [at_goal]}
"""

BAYES_NET = """\
name: push
nodes:
  - {name: go, states: [push, hold], cpt: [0.9, 0.1]}
effects:
  - node: go
    behaviors: {push: forward}
"""


def scenario_text(expect: str, *, name: str = "line", cylinder: bool = True) -> str:
    positions = f"[[{CYL_X}, {CYL_Y}]]" if cylinder else "[]"
    body = f"""\
    name: {name}
    world: line
    seed: 0
    arena: {{width: 1.0, height: 1.0}}
    static_obstacles: {{radius: {CYL_R}, positions: {positions}}}
    goal: {{x: 0.9, y: 0.5, radius: 0.05}}
    robot: {{start: {{x: [0.06, 0.15], y: [0.06, 0.94]}}, max_speed: 0.5}}
    time_limit: 5
    controller:
      behavior_network: nets/line-bn.yaml
      bayesian_network: nets/push.yaml
      engine: prior
      dynamics: pick
      perception: always
    """
    return textwrap.dedent(body) + textwrap.dedent(expect)


def write_suite(pytester: pytest.Pytester, files: Mapping[str, str], ini: str = '["scen"]') -> Path:
    pytester.makefile(".toml", pyproject=f"[tool.pytest.ini_options]\nbayesarb_scenarios = {ini}\n")
    nets = pytester.path / "scen" / "nets"
    nets.mkdir(parents=True, exist_ok=True)
    (nets / "line-bn.yaml").write_text(BEHAVIOR_NET)
    (nets / "push.yaml").write_text(BAYES_NET)
    for rel, text in files.items():
        path = pytester.path / rel
        path.parent.mkdir(parents=True, exist_ok=True)
        path.write_text(text)
    return pytester.path


def geometric_outcome(text: str, seed: int) -> str:
    """Independent truth: the robot drives straight along +x from its seeded start."""
    import yaml

    doc = yaml.safe_load(text)
    doc["controller"] = {"behavior_network": __file__}  # the loader only needs an existing file here
    s = scenario_from_dict(doc)
    _, y, _ = sample_layout(s, seed).robot
    if doc["static_obstacles"]["positions"] and abs(y - CYL_Y) < CYL_R + ROBOT_R:
        return "collision"
    return "success"


def seeds_with(outcome: str, text: str, candidates: range = range(40)) -> list[int]:
    return [s for s in candidates if geometric_outcome(text, s) == outcome]


# -- tests -----------------------------------------------------------------------------


def test_the_geometry_gives_both_outcomes() -> None:
    text = scenario_text("")
    assert seeds_with("success", text) and seeds_with("collision", text)


def test_single_run_items_one_per_seed_pass(pytester: pytest.Pytester, fake_host: PluginHost) -> None:
    probe = scenario_text("")
    good = seeds_with("success", probe)[:3]
    write_suite(pytester, {"scen/ok.yaml": scenario_text(f"expect: {{seeds: {good}, outcome: success}}\n")})
    result = pytester.runpytest("-v")
    result.assert_outcomes(passed=3)
    for s in good:
        result.stdout.fnmatch_lines([f"*ok.yaml::line?seed={s}? PASSED*"])


def test_single_run_failure_is_readable_and_writes_the_trace(pytester: pytest.Pytester, fake_host: PluginHost) -> None:
    probe = scenario_text("")
    bad = seeds_with("collision", probe)[0]
    write_suite(pytester, {"scen/bad.yaml": scenario_text(f"expect: {{seeds: [{bad}], outcome: success}}\n")})
    result = pytester.runpytest()
    result.assert_outcomes(failed=1)
    out = result.stdout.str()
    assert "Traceback" not in out and "raise ScenarioCheckFailed" not in out
    result.stdout.fnmatch_lines([
        "*scenario 'line'*did not meet its expectations*",
        "*expected: *outcome=success*",
        f"*seed {bad}, proposed arm: collision (hit cylinder:cylinder0)*",
        "*failed: outcome 'collision', expected 'success'*",
        "*trace: *trace.jsonl*",
    ])
    trace_line = next(line for line in out.splitlines() if "trace: " in line)
    trace = Path(trace_line.split("trace: ", 1)[1].strip())
    assert trace.is_file() and trace.read_text().count("\n") >= 1
    assert (trace.parent / "summary.json").is_file()
    assert f"seed{bad}" in str(trace.parent)


def test_success_rate_batch_uses_compare_seeds(pytester: pytest.Pytester, fake_host: PluginHost) -> None:
    probe = scenario_text("")
    seeds = trial_seeds(7, 12)
    k = sum(geometric_outcome(probe, s) == "success" for s in seeds)
    assert 0 < k < 12  # the batch must mix outcomes for this test to mean anything
    exact = scenario_text(f"expect: {{trials: 12, seed: 7, min_success_rate: {k / 12}}}\n", name="exact")
    above = scenario_text(f"expect: {{trials: 12, seed: 7, min_success_rate: {(k + 1) / 12}}}\n", name="above")
    write_suite(pytester, {"scen/exact.yaml": exact, "scen/above.yaml": above})
    result = pytester.runpytest("-v")
    result.assert_outcomes(passed=1, failed=1)
    result.stdout.fnmatch_lines([
        "*exact.yaml::exact?proposed,trials=12,base_seed=7? PASSED*",
        f"*failed: proposed success rate {k / 12:.3f} ({k}/12), expected at least*",
    ])
    assert "Traceback" not in result.stdout.str()


def test_max_collisions_counts_colliding_trials(pytester: pytest.Pytester, fake_host: PluginHost) -> None:
    probe = scenario_text("")
    hits = sum(geometric_outcome(probe, s) == "collision" for s in trial_seeds(3, 10))
    assert hits > 0
    write_suite(pytester, {
        "scen/limit.yaml": scenario_text(f"expect: {{trials: 10, seed: 3, max_collisions: {hits}}}\n", name="limit"),
        "scen/tight.yaml": scenario_text(f"expect: {{trials: 10, seed: 3, max_collisions: {hits - 1}}}\n",
                                         name="tight"),
    })
    result = pytester.runpytest("-v")
    result.assert_outcomes(passed=1, failed=1)
    result.stdout.fnmatch_lines([f"*failed: {hits} of 10 proposed trials collided*expected at most {hits - 1}*"])


def test_margin_runs_both_arms(pytester: pytest.Pytester, fake_host: PluginHost) -> None:
    # without the cylinder, the bias (forward) always reaches the goal and the baseline
    # (stay, the first module) always times out: the margin is exactly 1
    write_suite(pytester, {
        "scen/margin.yaml": scenario_text("expect: {trials: 4, min_margin: 1.0}\n", name="m", cylinder=False),
        "scen/behav.yaml": scenario_text(
            "expect: {trials: 3, arm: baseline, behaviors_present: [stay], behaviors_absent: [forward]}\n",
            name="b", cylinder=False),
        "scen/behav-bad.yaml": scenario_text(
            "expect: {seeds: [1], arm: baseline, behaviors_present: [forward]}\n", name="bb", cylinder=False),
        "scen/late.yaml": scenario_text("expect: {seeds: [1], max_time_to_goal_s: 0.5}\n", name="late",
                                        cylinder=False),
    })
    result = pytester.runpytest("-v")
    result.assert_outcomes(passed=2, failed=2)
    result.stdout.fnmatch_lines([
        "*behav.yaml::b?baseline,trials=3,base_seed=0? PASSED*",
        "*margin.yaml::m?baseline+proposed,trials=4,base_seed=0? PASSED*",
    ])
    out = result.stdout.str()
    assert "behavior 'forward' never ran, expected it to" in out
    assert "time to goal" in out and "expected at most 0.5 s" in out


def test_invalid_scenario_is_one_failing_item_with_the_loader_message(pytester: pytest.Pytester,
                                                                       fake_host: PluginHost) -> None:
    broken = scenario_text("expect: {outcome: success}\n").replace("time_limit: 5", "time_limit: -5")
    write_suite(pytester, {"scen/broken.yaml": broken, "scen/syntax.yaml": "expect: [unclosed\n"})
    result = pytester.runpytest("-v")
    result.assert_outcomes(failed=2)
    result.stdout.fnmatch_lines([
        "*invalid scenario file: *broken.yaml: time_limit: *greater than 0*",
        "*invalid scenario file: *syntax.yaml: invalid YAML*",
    ])
    assert "Traceback" not in result.stdout.str()


def test_unknown_plugin_name_fails_the_item_with_suggestion(pytester: pytest.Pytester, fake_host: PluginHost) -> None:
    text = scenario_text("expect: {outcome: success}\n").replace("world: line", "world: lyne")
    write_suite(pytester, {"scen/typo.yaml": text})
    result = pytester.runpytest()
    result.assert_outcomes(failed=1)
    result.stdout.fnmatch_lines(["*could not run: *typo.yaml: world: unknown world 'lyne' (did you mean 'line'?)*"])
    assert "Traceback" not in result.stdout.str()


def test_only_expect_files_under_configured_paths_are_collected(pytester: pytest.Pytester,
                                                               fake_host: PluginHost) -> None:
    good = seeds_with("success", scenario_text(""))[0]
    expect = f"expect: {{seeds: [{good}], outcome: success}}\n"
    write_suite(pytester, {
        "scen/a.yaml": scenario_text(expect, name="a"),
        "scen/sub/b.yml": scenario_text(expect, name="b").replace("nets/", "../nets/"),
        "scen/no-expect.yaml": scenario_text(""),
        "elsewhere/c.yaml": scenario_text(expect, name="c").replace("nets/", "../scen/nets/"),
    })
    result = pytester.runpytest("--collect-only", "-q", "scen", "elsewhere")
    out = result.stdout.str()
    assert "a.yaml::a[seed=" in out and "b.yml::b[seed=" in out
    assert "no-expect" not in out and "c.yaml" not in out
    # the command-line option replaces the ini option
    result = pytester.runpytest("--collect-only", "-q", "--bayesarb-scenarios", "elsewhere", "elsewhere")
    out = result.stdout.str()
    assert "c.yaml::c[seed=" in out and "a.yaml" not in out


def test_bare_pytest_adds_scenario_paths_to_testpaths(pytester: pytest.Pytester, fake_host: PluginHost) -> None:
    good = seeds_with("success", scenario_text(""))[0]
    write_suite(pytester, {"scen/a.yaml": scenario_text(f"expect: {{seeds: [{good}], outcome: success}}\n")})
    pytester.makefile(".toml", pyproject='[tool.pytest.ini_options]\nbayesarb_scenarios = ["scen"]\n'
                                         'testpaths = ["tests"]\n')
    pytester.mkdir("tests")
    (pytester.path / "tests" / "test_x.py").write_text("def test_x():\n    pass\n")
    result = pytester.runpytest()
    result.assert_outcomes(passed=2)
    # explicit paths on the command line are honoured as given
    result = pytester.runpytest("tests")
    result.assert_outcomes(passed=1)


def test_reportinfo_names_file_scenario_and_seeds(pytester: pytest.Pytester, fake_host: PluginHost) -> None:
    write_suite(pytester, {
        "scen/a.yaml": scenario_text("expect: {seeds: [4, 9], outcome: success}\n", name="alpha"),
        "scen/r.yaml": scenario_text("expect: {trials: 5, seed: 2, min_success_rate: 0.1}\n", name="rate"),
    })
    items = pytester.getitems(pytester.path / "scen")
    info = {item.name: item.reportinfo() for item in items}
    assert set(info) == {"alpha[seed=4]", "alpha[seed=9]", "rate[proposed,trials=5,base_seed=2]"}
    path, line, text = info["alpha[seed=9]"]
    assert Path(path).name == "a.yaml" and line is None and "alpha" in text and "seed 9" in text
    assert "5 trials from base seed 2" in info["rate[proposed,trials=5,base_seed=2]"][2]
    assert items[0].batch.seeds  # the batch of the rate item holds the compare seeds
    rate_item = next(i for i in items if i.name.startswith("rate"))
    assert list(rate_item.batch.seeds) == trial_seeds(2, 5)


def test_rate_expectation_without_trials_is_a_clear_failure(pytester: pytest.Pytester, fake_host: PluginHost) -> None:
    write_suite(pytester, {"scen/r.yaml": scenario_text("expect: {min_success_rate: 0.5}\n")})
    result = pytester.runpytest()
    result.assert_outcomes(failed=1)
    result.stdout.fnmatch_lines(["*r.yaml: expect: *need expect.trials*"])


# -- end to end, on the real plugins ---------------------------------------------------

ROOT = Path(__file__).resolve().parent.parent


def test_end_to_end_on_a_real_regression_scenario(pytester: pytest.Pytester) -> None:
    """The shipped empty-pen scenario passes; the same scenario expecting a turn fails
    readably. Runs on the installed plugins (the kinematic world and the Khepera kit), in
    a subprocess: loading every plugin inside an in-process run would leave pytester to
    unload compiled modules that cannot be imported twice."""
    src = (ROOT / "scenarios" / "regression" / "empty_pen_network_alone.yaml").read_text()
    head, _ = src.split("expect:", 1)
    pytester.makefile(".toml", pyproject='[tool.pytest.ini_options]\nbayesarb_scenarios = ["scen"]\n')
    (pytester.path / "scen").mkdir()
    (pytester.path / "scen" / "pen.yaml").write_text(src)
    (pytester.path / "scen" / "turn.yaml").write_text(
        head.replace("name: empty-pen-network-alone", "name: must-turn")
        + "expect: {arm: baseline, seeds: [0], behaviors_present: [turn_left]}\n")
    result = pytester.runpytest_subprocess("-v", "-p", "no:randomly")
    result.assert_outcomes(passed=3, failed=1)
    result.stdout.fnmatch_lines([
        "*pen.yaml::empty-pen-network-alone?seed=0? PASSED*",
        "*failed: behavior 'turn_left' never ran, expected it to*",
        "*trace: *baseline-seed0*trace.jsonl*",
    ])
    assert "Traceback" not in result.stdout.str()
