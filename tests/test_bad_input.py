"""Every file of the bad-input corpus (``tests/bad_input/``) gets a clear error.

Each case runs the natural command (``validate`` for a file, ``run`` where the problem
is a plugin name only the plugin host knows, ``infer`` for evidence, ``spread`` for a
behavior network run alone) through :func:`bayesarb.cli.main` and requires exit code 2
and a message that names the file, the key path and the problem -- never a traceback.
A few cases also run in a subprocess, to check the real exit code and stderr.
"""

from __future__ import annotations

import subprocess
import sys
from dataclasses import dataclass
from pathlib import Path

import pytest

from bayesarb import cli

CORPUS = Path(__file__).parent / "bad_input"
OK = CORPUS / "ok"


@dataclass(frozen=True)
class Case:
    file: str
    command: str  # validate | run | infer | spread
    fragments: tuple[str, ...]  # each must appear in the message (besides the file name)
    extra: tuple[str, ...] = ()  # more command-line arguments

    @property
    def id(self) -> str:
        return f"{self.command}:{self.file}" + (":" + "_".join(self.extra) if self.extra else "")


CASES = [
    # scenario files: syntax and encoding
    Case("scenario_broken_yaml.yaml", "validate", ("invalid YAML", "line 6")),
    Case("scenario_tab_indent.yaml", "validate", ("invalid YAML", "line 17", "'\\t'")),
    Case("scenario_duplicate_key.yaml", "validate", ("duplicate key 'seed'", "line 5")),
    Case("scenario_not_mapping.yaml", "validate", ("must be a mapping", "list")),
    Case("scenario_empty.yaml", "validate", ("empty",)),
    Case("scenario_scalar.yaml", "validate", ("mapping",)),
    Case("scenario_binary.yaml", "validate", ("not a text file",)),
    Case("scenario_latin1.yaml", "validate", ("not UTF-8",)),
    # scenario files: schema
    Case("scenario_missing_goal.yaml", "validate", ("goal", "required key is missing")),
    Case("scenario_missing_robot_start.yaml", "validate", ("robot.start", "required key is missing")),
    Case("scenario_missing_controller_network.yaml", "validate", ("controller.behavior_network", "missing")),
    Case("scenario_wrong_type_time_limit.yaml", "validate", ("time_limit", "number", "'soon'")),
    Case("scenario_wrong_type_arena.yaml", "validate", ("arena", "dictionary")),
    Case("scenario_unknown_key.yaml", "validate", ("noice", "unknown key", "did you mean 'noise'")),
    Case("scenario_negative_speed.yaml", "validate", ("moving_obstacles[0].speed", "greater than or equal to 0", "-0.08")),
    Case("scenario_negative_max_speed.yaml", "validate", ("robot.max_speed", "greater than 0", "-0.12")),
    Case("scenario_noise_out_of_range.yaml", "validate", ("noise", "less than or equal to 1")),
    Case("scenario_bad_expect.yaml", "validate", ("expect.outcome", "'win'")),
    Case("scenario_bad_control_step.yaml", "validate", ("control_step", "greater than 0")),
    # scenario files: geometry
    Case("scenario_obstacle_outside.yaml", "validate", ("static_obstacles.positions[1]", "outside")),
    Case("scenario_start_in_obstacle.yaml", "validate", ("robot.start", "inside static obstacle")),
    Case("scenario_goal_outside.yaml", "validate", ("goal", "outside the arena")),
    Case("scenario_region_reversed.yaml", "validate", ("robot.start", "lower bound 0.5 is above upper bound 0.1")),
    Case("scenario_moving_start_outside.yaml", "validate", ("moving_obstacles[0].start", "outside the arena")),
    Case("scenario_too_crowded.yaml", "validate", ("static_obstacles.count", "do not fit")),
    # scenario files: referenced files and plugin names
    Case("scenario_missing_file.yaml", "validate", ("controller.behavior_network", "not found", "no-such-network.yaml")),
    Case("scenario_missing_file.yaml", "run", ("controller.behavior_network", "not found")),
    Case("scenario_unknown_world.yaml", "run", ("world", "unknown world 'kinematc'", "did you mean 'kinematic'")),
    Case("scenario_unknown_engine.yaml", "run", ("controller.engine", "unknown engine 'exakt'", "did you mean 'exact'")),
    Case("scenario_unknown_dynamics.yaml", "run", ("controller.dynamics", "unknown dynamics 'mase'",
                                                   "did you mean 'maes'")),
    Case("scenario_unknown_motion.yaml", "run", ("moving_obstacles[0].motion", "unknown motion 'straigth'",
                                                 "did you mean 'straight'")),
    # Bayesian networks
    Case("bayes_cycle.yaml", "validate", ("nodes", "cycle", "a -> b -> c -> a")),
    Case("bayes_row_sum.yaml", "validate", ("nodes[1] (b).cpt[1]", "a=f", "sums to 0.9")),
    Case("bayes_cpt_shape.yaml", "validate", ("nodes[2] (b).cpt", "shape [2, 2]", "expected [2, 2, 2]")),
    Case("bayes_unknown_parent.yaml", "validate", ("nodes[1] (turn).parents[0]", "'distanse'", "did you mean 'distance'")),
    Case("bayes_negative_probability.yaml", "validate", ("nodes[0] (a).cpt", "outside [0, 1]")),
    Case("bayes_duplicate_state.yaml", "validate", ("nodes[0] (a).states", "duplicate state 't'")),
    Case("bayes_cpt_not_numbers.yaml", "validate", ("nodes[0] (a).cpt", "numbers")),
    Case("bayes_no_nodes.yaml", "validate", ("nodes", "non-empty")),
    Case("bayes_effect_unknown_state.yaml", "validate", ("effects[0].behaviors", "'turn_lft'", "did you mean")),
    Case("bayes_cycle.yaml", "infer", ("cycle",)),
    # evidence on the command line (the network itself is valid)
    Case("ok/bayes.yaml", "infer", ("distance_of_obstacle'", "did you mean 'distance_of_obstacles'"),
         ("--evidence", "distance_of_obstacle=approach")),
    Case("ok/bayes.yaml", "infer", ("--engine", "unknown engine 'exakt'", "did you mean 'exact'"),
         ("--engine", "exakt")),
    Case("ok/bayes.yaml", "infer", ("distance_of_obstacles", "'near'", "approach")),
    Case("ok/bayes.yaml", "infer", ("side", "2 states"), ("--soft", "side=0.2,0.3,0.5")),
    Case("ok/bayes.yaml", "infer", ("--evidence", "NODE=STATE"), ("--evidence", "side")),
    # behavior networks
    Case("bn_empty.yaml", "validate", ("modules", "non-empty list of modules")),
    Case("bn_unknown_behavior.yaml", "validate", ("modules[0].behavior", "'go_stright'", "did you mean 'go_straight'")),
    Case("bn_negative_parameter.yaml", "validate", ("parameters.theta", "> 0")),
    Case("bn_unknown_parameter.yaml", "validate", ("parameters.thetta", "did you mean 'theta'")),
    Case("bn_module_wrong_type.yaml", "validate", ("modules[0].preconditions", "list")),
    Case("bn_empty.yaml", "spread", ("modules", "non-empty"), ("--state", "nothing")),
    Case("ok/bn.yaml", "spread", ("--bias", "'go_stright'", "did you mean 'go_straight'"),
         ("--state", "nothing", "--bias", "go_stright=5")),
]
CASES += [
    # kind 1: a user's mistake that used to surface as an internal error mid-run
    Case("ok/scenario.yaml", "run", ("--seed", "non-negative", "'-1'"), ("--seed", "-1")),
    Case("ok/scenario.yaml", "compare", ("--trials", "1,000,000,000", "above the limit", "BAYESARB_MAX_TRIALS"),
         ("--trials", "1000000000")),
    Case("scenario_time_limit_inf.yaml", "validate", ("time_limit", "finite", "inf")),
    Case("scenario_speed_inf.yaml", "run", ("moving_obstacles[0].speed", "finite", "inf")),
    Case("scenario_rays_huge.yaml", "validate", ("sensors.ir.params.rays", "1,000,000", "limit of 64",
                                                 "BAYESARB_MAX_RAYS")),
    # kind 2: unbounded work or memory, refused with the limit and how to raise it
    Case("scenario_alias_bomb.yaml", "validate", ("aliases expanded", "1,000,000", "YAML nodes")),
    Case("scenario_time_limit_huge.yaml", "validate", ("time_limit", "ticks per episode", "BAYESARB_MAX_TICKS")),
    Case("scenario_control_step_tiny.yaml", "run", ("time_limit", "1e-09", "ticks per episode")),
    Case("scenario_physics_step_tiny.yaml", "validate", ("physics_step", "physics steps per episode",
                                                         "BAYESARB_MAX_PHYSICS_STEPS")),
    Case("scenario_many_positions.yaml", "validate", ("static_obstacles.positions", "1,001", "fixed positions")),
    Case("bayes_many_states.yaml", "validate", ("nodes[0] (big).states", "1,001", "BAYESARB_MAX_STATES")),
    Case("bayes_too_many_cells.yaml", "validate", ("nodes[20] (child).cpt", "CPT cells", "BAYESARB_MAX_CPT_CELLS")),
    Case("ok/bn.yaml", "spread", ("--ticks", "100,000,000", "spread ticks"),
         ("--state", "nothing", "--ticks", "100000000")),
    Case("ok/bayes.yaml", "engines", ("--random-evidence", "100,000,000", "random evidence rows"),
         ("--random-evidence", "100000000")),
    # kind 3: nonsense that validated
    Case("scenario_seed_yes.yaml", "validate", ("seed", "'yes'", "integer")),
    Case("scenario_heading_nan.yaml", "validate", ("robot.start.heading", "finite", "nan")),
    Case("scenario_arena_inf.yaml", "validate", ("arena.width", "finite", "inf")),
    Case("scenario_goal_radius_inf.yaml", "validate", ("goal.radius", "finite")),
    Case("scenario_intensity_inf.yaml", "validate", ("goal.intensity", "finite")),
    Case("scenario_start_on_moving.yaml", "validate", ("moving_obstacles[0].start", "overlaps the robot's start")),
    Case("scenario_start_in_goal.yaml", "validate", ("robot.start", "inside the goal area")),
    Case("scenario_goal_in_cylinder.yaml", "validate", ("goal", "inside static obstacle cylinder1")),
    Case("scenario_unknown_sensor.yaml", "validate", ("sensors.sonar", "unknown sensor 'sonar'", "ir, light")),
    Case("scenario_absent_typo.yaml", "validate", ("expect.behaviors_absent[0]", "'turn_lefft'",
                                                   "did you mean 'turn_left'")),
    Case("scenario_unproduced_precondition.yaml", "validate", (
        "bn_unproduced_precondition.yaml: modules[0].preconditions[0]", "'near_wall'", "never produces it")),
    Case("bn_unproduced_precondition.yaml", "spread", ("near_light",), ("--state", "near_light")),
    Case("scenario_states_reversed.yaml", "validate", (
        "bayes_states_reversed.yaml: nodes[0] (distance0).states", "['far', 'near']", "['near', 'far']",
        "another order")),
    Case("bayes_states_reversed.yaml", "infer", ("--soft", "2 states"), ("--soft", "distance0=1,2,3")),
    # kind 4: the right file and the key path
    Case("scenario_perception_param_typo.yaml", "validate", ("controller.perception_params.near_treshold",
                                                             "did you mean 'near_threshold'")),
    Case("scenario_sensor_param_typo.yaml", "run", ("sensors.ir.params.rayz", "did you mean 'rays'")),
    Case("scenario_engine_option_typo.yaml", "validate", ("controller.engine_options.merge_limt",
                                                          "did you mean 'merge_limit'")),
    Case("scenario_motion_param_typo.yaml", "validate", ("moving_obstacles[0].params.turn_distanse",
                                                         "did you mean 'turn_distance'")),
    Case("scenario_parameters_typo.yaml", "validate", ("scenario_parameters_typo.yaml: controller.parameters.thetta",
                                                       "did you mean 'theta'")),
    Case("scenario_behavior_param_typo.yaml", "validate", ("controller.behavior_params.go_straight.sped",
                                                           "did you mean 'speed'")),
    Case("bayes_empty_states.yaml", "validate", ("nodes[0] (rain).states", "non-empty")),
    Case("bayes_boolean_states.yaml", "validate", ("nodes[0] (rain).states[0]", "got True", "quote it")),
    Case("scenario_region_outside.yaml", "validate", ("static_obstacles.region", "outside the 1.0 x 1.0 m arena")),
    Case("scenario_network_is_dir.yaml", "validate", ("controller.behavior_network", "is a directory")),
    Case("scenario_utf16.yaml", "validate", ("UTF-16", "save it as UTF-8")),
    # found by hostile input: an internal error, or nonsense that validated
    Case("scenario_min_gap_huge.yaml", "validate", ("static_obstacles.min_gap", "less than or equal to 1000",
                                                    "1e+300")),
    Case("scenario_expect_arm_typo.yaml", "validate", ("expect.arm", "unknown arm 'propsed'",
                                                       "did you mean 'proposed'")),
    Case("scenario_expect_arm_typo.yaml", "run", ("expect.arm", "unknown arm 'propsed'")),
    Case("bn_parameter_tiny.yaml", "validate", ("parameters.gamma", "must be at least 1e-06", "1e-308")),
    Case("bn_goal_strength_huge.yaml", "validate", ("goals.reach_goal", "at most 1e+06", "1e+308")),
    Case("bn_goal_strength_huge.yaml", "spread", ("goals.reach_goal", "at most 1e+06"), ("--state", "nothing")),
    Case("bayes_effect_weight_huge.yaml", "validate", ("effects[0].weight", "[-1e+06, 1e+06]", "1e+308")),
    Case("ok/bn.yaml", "spread", ("--bias", "'go_straight'", "at most 1e+06", "'1e308'"),
         ("--state", "nothing", "--bias", "go_straight=1e308")),
    Case("bayes_cpt_quoted_numbers.yaml", "validate", ("nodes[0] (a).cpt", "must be nested lists of numbers",
                                                       "got '0.5'")),
    Case("bayes_cpt_booleans.yaml", "validate", ("nodes[0] (a).cpt", "got True", "true/false is not a number")),
    Case("scenario_time_limit_below_step.yaml", "validate", ("time_limit", "must be at least control_step (0.1 s)",
                                                              "not one tick fits in 0.05 s")),
    Case("scenario_arm_bias_no.yaml", "validate", ("arms.quiet.bias", "valid boolean", "got 'no'",
                                                   "unquoted no is a string")),
    Case("scenario_arm_parameter_bool.yaml", "validate", ("arms.cautious.parameters.theta", "valid number",
                                                          "got True")),
    # an arm's value that the built controller refuses is named at the arm's key, not controller.*
    Case("scenario_arm_bad_values.yaml", "validate", ("arms.cautious.parameters.theta", "must be > 0, got -5.0")),
    # ... and compare refuses the file whichever arms it is asked to run
    Case("scenario_arm_bad_values.yaml", "compare", ("arms.cautious.parameters.theta", "must be > 0, got -5.0"),
         ("--arms", "baseline", "--trials", "1")),
    Case("scenario_arm_bad_values.yaml", "run", ("arms.quick.engine", "unknown engine 'exakt'",
                                                 "did you mean 'exact'"), ("--arm", "quick")),
    Case("scenario_arm_bad_values.yaml", "run", ("arms.chatty.behavior_params.go_straight.sped",
                                                 "did you mean 'speed'"), ("--arm", "chatty")),
]
CASES += [
    # --state is a list of propositions: an empty item or a repeated one is a slip, not a state
    Case("ok/bn.yaml", "spread", ("--state", "proposition 'nothing' is given twice"), ("--state", "nothing,nothing")),
    Case("ok/bn.yaml", "spread", ("--state", "item 1 of ',,' is empty"), ("--state", ",,")),
    Case("ok/bn.yaml", "spread", ("--state", "item 2 of 'nothing,,near_light' is empty"),
         ("--state", "nothing,,near_light")),
    # ... and so is --engines: a repeat used to be merged silently, an empty item dropped
    Case("ok/bayes.yaml", "engines", ("--engines", "engine 'exact' is given twice"), ("--engines", "exact,exact")),
    Case("ok/bayes.yaml", "engines", ("--engines", "item 2 of 'exact,,pomegranate' is empty"),
         ("--engines", "exact,,pomegranate")),
    # ... and so is an engine's option given twice (the last one used to win)
    Case("ok/bayes.yaml", "engines", ("--engine-option", "option 'merge_limit' of engine 'exact' is given twice"),
         ("--engine-option", "exact.merge_limit=1", "--engine-option", "exact.merge_limit=2")),
]
CASES += [
    # contradictions: an expectation no run can meet, an effect that decides its own winner (goals nobody achieves or threatens are warnings:
    # tests/test_cli_validate.py)
    Case("scenario_expect_present_and_absent.yaml", "validate", (
        "expect.behaviors_absent[0]", "'go_straight' is also in expect.behaviors_present (at [1])")),
    Case("scenario_expect_present_and_absent.yaml", "run", ("expect.behaviors_absent[0]", "no run can both")),
    Case("bayes_effect_gates_itself.yaml", "validate", ("effects[0].gate.turn", "'turn' gates itself")),
]
CASES += [
    # a kit parameter's list items are checked against the item type, at their index
    Case("scenario_sensor_index_fraction.yaml", "validate", ("controller.perception_params.near_sensors[0]",
                                                             "must be an integer, got 1.5")),
    Case("scenario_waypoint_quoted.yaml", "validate", ("moving_obstacles[0].params.points[1][0]",
                                                       "must be a number, got '0.5'")),
]
CASES += [
    # a name the command line could not repeat (it splits at '=' and strips spaces)
    Case("bayes_node_name_equals.yaml", "validate", ("nodes[0].name", "'speed=fast' must not contain '='")),
    Case("bayes_state_spaces.yaml", "validate", ("nodes[0] (a).states[0]", "'near ' has leading or trailing spaces")),
]
CASES += [
    # geometry that no robot or pen has, which ran without a word
    Case("scenario_wheels_wider_than_body.yaml", "validate", ("robot.wheel_distance", "(1.0 m apart) do not fit",
                                                              "robot.diameter 0.07 m")),
    Case("scenario_wall_no_length.yaml", "validate", ("arena.walls[1]", "starts and ends at (0.6, 0.2)",
                                                      "no length")),
    Case("scenario_waypoint_outside.yaml", "validate", ("moving_obstacles[0].params.points[1]",
                                                        "[0.5, 1.3] lies outside the arena (1 x 1 m)")),
]
# the bn_unproduced_precondition case above is the network alone: it is valid without a perception
CASES.remove(Case("bn_unproduced_precondition.yaml", "spread", ("near_light",), ("--state", "near_light")))

# the evidence case whose state is misspelt needs its own argument
CASES[CASES.index(Case("ok/bayes.yaml", "infer", ("distance_of_obstacles", "'near'", "approach")))] = Case(
    "ok/bayes.yaml", "infer", ("distance_of_obstacles", "'near'", "approach"),
    ("--evidence", "distance_of_obstacles=near"))


def _argv(case: Case) -> list[str]:
    path = str(CORPUS / case.file)
    if case.command == "run":
        return ["run", path, *(case.extra or ("--seed", "1"))]
    if case.command == "engines":
        return ["engines", "compare", path, *case.extra]
    return [case.command, path, *case.extra]


def _fragments_with_file(case: Case) -> tuple[str, ...]:
    if case.file.startswith("ok/") and case.extra:
        return case.fragments  # the problem is in a command-line argument, which the message names
    return (Path(case.file).name, *case.fragments)


def test_the_corpus_is_large_and_every_file_is_used() -> None:
    files = {p.name for p in CORPUS.iterdir() if p.is_file()}
    used = {Path(c.file).name for c in CASES}
    # a network file a scenario of the corpus refers to is checked through that scenario
    texts = [(CORPUS / c.file).read_bytes().decode("utf-8", "ignore") for c in CASES]
    used |= {name for name in files if any(name in text for text in texts)}
    assert len(files) >= 30
    assert files <= used, f"corpus files without a case: {sorted(files - used)}"


@pytest.mark.parametrize("case", CASES, ids=lambda c: c.id)
def test_bad_input_exits_2_with_a_clear_message(case: Case, capsys: pytest.CaptureFixture[str]) -> None:
    code = cli.main(_argv(case))
    out, err = capsys.readouterr()
    message = out + err
    assert code == 2, f"exit code {code}, message: {message}"
    assert "Traceback" not in message and "internal error" not in message
    for fragment in _fragments_with_file(case):
        assert fragment in message, f"{fragment!r} missing from: {message}"
    assert len(message.strip().splitlines()) <= 25, "one screen at most"


@pytest.mark.parametrize("name", ["scenario_binary.yaml", "bayes_cycle.yaml", "scenario_unknown_world.yaml"])
def test_the_real_command_exits_2_without_traceback(name: str) -> None:
    command = "run" if "unknown_world" in name else "validate"
    proc = subprocess.run([sys.executable, "-m", "bayesarb", command, str(CORPUS / name)],
                          capture_output=True, text=True, timeout=60)
    message = proc.stdout + proc.stderr
    assert proc.returncode == 2, message
    assert name in message and "Traceback" not in message


def test_the_valid_files_validate() -> None:
    assert cli.main(["validate", str(OK / "scenario.yaml"), str(OK / "bayes.yaml"), str(OK / "bn.yaml")]) == 0


def test_yaml_1_2_files_a_yaml_1_1_loader_got_wrong_validate_and_mean_what_they_say() -> None:
    from bayesarb.bayesnet import load_bayesnet
    from bayesarb.scenario import load_scenario

    assert cli.main(["validate", str(OK / "scenario_merge.yaml"), str(OK / "bayes_yes_no.yaml")]) == 0
    # the merge key copies every key of the anchored mapping; the mapping's own keys win
    one, two = load_scenario(OK / "scenario_merge.yaml").moving_obstacles
    assert (two.name, two.motion, two.speed) == ("two", one.motion, one.speed) == ("two", "straight", 0.05)
    assert (two.start.x, two.start.y) == (0.3, 0.7)
    # unquoted yes/no/on/off are the strings written
    model = load_bayesnet(OK / "bayes_yes_no.yaml")
    assert model.node("raining").states == ("yes", "no") and model.node("lamp").states == ("on", "off")


SWEEP = Path(__file__).parent.parent / "scenarios" / "sweeps" / "head_on_speed_noise.yaml"


@pytest.mark.parametrize("argv, file, said", [
    # each listed what the file lacked as the expected kind: 'goal: required key is missing
    # (and 7 more problem(s))', "nodes: unknown key 'nodes' (did you mean 'modules'?)"
    (["run", str(SWEEP)], SWEEP, "is a sweep file, not a scenario ('bayesarb sweep' runs it)"),
    (["compare", str(OK / "bn.yaml")], OK / "bn.yaml", "is a behavior network, not a scenario"),
    (["explain", str(OK / "bayes.yaml")], OK / "bayes.yaml", "is a Bayesian network, not a scenario"),
    (["sweep", str(OK / "scenario.yaml"), "--dry-run"], OK / "scenario.yaml",
     "is a scenario, not a sweep file ('bayesarb run', 'compare' and 'explain' run it)"),
    (["infer", str(OK / "bn.yaml")], OK / "bn.yaml", "is a behavior network, not a Bayesian network"),
    (["spread", str(OK / "bayes.yaml"), "--state", "nothing"], OK / "bayes.yaml",
     "is a Bayesian network, not a behavior network ('bayesarb infer' queries it)"),
    (["run", str(OK / "scenario.yaml"), "--set", "controller.bayesian_network=bn.yaml"], OK / "bn.yaml",
     "is a behavior network, not a Bayesian network"),
])
def test_a_file_of_another_kind_is_named_as_that_kind(argv: list[str], file: Path, said: str,
                                                      capsys: pytest.CaptureFixture[str]) -> None:
    code = cli.main(argv)
    message = "".join(capsys.readouterr())
    assert code == 2 and f"{file}: {said}" in message and "internal error" not in message, message


def test_a_file_that_means_to_be_its_kind_keeps_its_own_errors(tmp_path: Path,
                                                               capsys: pytest.CaptureFixture[str]) -> None:
    # a behavior network with a stray 'nodes' key is a behavior network with an unknown key
    bad = tmp_path / "bn.yaml"
    bad.write_text((OK / "bn.yaml").read_text() + "nodes: []\n")
    assert cli.main(["spread", str(bad), "--state", "nothing"]) == 2
    assert "nodes: unknown key 'nodes'" in capsys.readouterr().err
