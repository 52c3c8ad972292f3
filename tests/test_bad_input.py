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
    Case("bayes_row_sum.yaml", "validate", ("nodes[1].cpt[1]", "a=f", "sums to 0.9")),
    Case("bayes_cpt_shape.yaml", "validate", ("nodes[2].cpt", "shape [2, 2]", "expected [2, 2, 2]")),
    Case("bayes_unknown_parent.yaml", "validate", ("nodes[1].parents[0]", "'distanse'", "did you mean 'distance'")),
    Case("bayes_negative_probability.yaml", "validate", ("nodes[0].cpt", "outside [0, 1]")),
    Case("bayes_duplicate_state.yaml", "validate", ("nodes[0].states", "duplicate state 't'")),
    Case("bayes_cpt_not_numbers.yaml", "validate", ("nodes[0].cpt", "numbers")),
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
# the evidence case whose state is misspelt needs its own argument
CASES[CASES.index(Case("ok/bayes.yaml", "infer", ("distance_of_obstacles", "'near'", "approach")))] = Case(
    "ok/bayes.yaml", "infer", ("distance_of_obstacles", "'near'", "approach"),
    ("--evidence", "distance_of_obstacles=near"))


def _argv(case: Case) -> list[str]:
    path = str(CORPUS / case.file)
    if case.command == "run":
        return ["run", path, "--seed", "1"]
    return [case.command, path, *case.extra]


def _fragments_with_file(case: Case) -> tuple[str, ...]:
    if case.file.startswith("ok/") and case.command in ("infer", "spread") and case.extra:
        return case.fragments  # the problem is in a command-line argument, which the message names
    return (Path(case.file).name, *case.fragments)


def test_the_corpus_is_large_and_every_file_is_used() -> None:
    files = {p.name for p in CORPUS.iterdir() if p.is_file()}
    used = {Path(c.file).name for c in CASES}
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
