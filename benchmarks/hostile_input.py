"""Held-out hostile-input pass over the real command line.

Cases of the five kinds of bad input (an internal error for a user's mistake, unbounded
work, nonsense accepted, the wrong file or no key path, folders that lie), none of them
files of ``tests/bad_input/``: variants built here from a valid scenario, so that the
root fixes are checked on input they were not written against. Each case runs
``python -m bayesarb ...`` in a subprocess and passes when it exits with the expected
code, its message holds every expected fragment (the file or option, the key path, the
culprit), it shows no traceback, and it took under 10 s and 500 MB.

    .venv/bin/python benchmarks/hostile_input.py [--jobs 2] [-v]

Prints one line per failing case (every case with ``-v``) and the pass rate.
"""

from __future__ import annotations

import argparse
import json
import os
import shutil
import subprocess
import sys
import tempfile
from concurrent.futures import ThreadPoolExecutor
from dataclasses import dataclass, field
from pathlib import Path
from typing import Callable

ROOT = Path(__file__).resolve().parent.parent
OK = ROOT / "tests" / "bad_input" / "ok"

BASE = """name: heldout
world: kinematic
seed: 3
arena: {width: 1.2, height: 1.0}
static_obstacles:
  radius: 0.03
  positions: [[0.6, 0.5], [0.4, 0.8]]
moving_obstacles:
  - name: runner
    motion: straight
    speed: 0.06
    start: {x: 0.8, y: 0.2, heading: 3.0}
  - name: drifter
    motion: wander
    speed: 0.04
    start: {x: 0.3, y: 0.3, heading: 1.0}
goal: {x: 1.05, y: 0.85, radius: 0.1}
robot:
  start: {x: 0.12, y: 0.12, heading: 0.5}
  max_speed: 0.1
noise: 0.04
time_limit: 4
controller:
  behavior_network: bn.yaml
  bayesian_network: bayes.yaml
"""

KHEPERA_BAYES = """name: kh
nodes:
  - name: distance_of_obstacles
    states: [approach, go_away]
    cpt: [0.5, 0.5]
  - name: left_object
    states: [front2left, left, rear2left, none]
    cpt: [0.25, 0.25, 0.25, 0.25]
  - name: turn
    states: [turn_left, turn_right]
    parents: [distance_of_obstacles]
    cpt: [[0.6, 0.4], [0.4, 0.6]]
effects:
  - node: turn
    behaviors: {turn_left: turn_left, turn_right: turn_right}
"""

MEASURE = """
import json, resource, subprocess, sys, time
t = time.monotonic()
try:
    proc = subprocess.run([sys.executable, "-m", "bayesarb", *sys.argv[2:]], capture_output=True, text=True,
                          timeout=30, cwd=sys.argv[1])
    code, message = proc.returncode, proc.stdout + proc.stderr
except subprocess.TimeoutExpired:
    code, message = "timeout", ""
print(json.dumps({"code": code, "message": message, "wall": time.monotonic() - t,
                  "peak_kib": resource.getrusage(resource.RUSAGE_CHILDREN).ru_maxrss}))
"""


@dataclass
class Case:
    kind: int
    name: str
    argv: list[str]
    fragments: tuple[str, ...]
    code: int = 2
    setup: Callable[[Path], None] | None = None
    result: dict = field(default_factory=dict)


def scenario(folder: Path, name: str, *subs: tuple[str, str], append: str = "") -> str:
    text = BASE
    for a, b in subs:
        if a not in text:
            raise AssertionError(f"{name}: {a!r} not in the base scenario")
        text = text.replace(a, b, 1)
    (folder / name).write_text(text + append, encoding="utf-8")
    return name


def network(folder: Path, name: str, text: str, encoding: str = "utf-8") -> str:
    (folder / name).write_bytes(text.encode(encoding))
    return name


def finished(folder: Path, name: str) -> Path:
    d = folder / name
    d.mkdir()
    arms = {a: {"success_rate": 0.5, "ci95": [0.4, 0.6], "trials": 4, "successes": 2} for a in ("baseline", "proposed")}
    (d / "summary.json").write_text(json.dumps({"scenario": name, "trials": 4, "seed": 0, "arms": arms}))
    return d


def build_cases(d: Path) -> list[Case]:
    shutil.copy(OK / "bn.yaml", d / "bn.yaml")
    shutil.copy(OK / "bayes.yaml", d / "bayes.yaml")
    network(d, "kh_bayes.yaml", KHEPERA_BAYES)
    (d / "taken.txt").write_text("x\n")
    (d / "a_folder").mkdir()
    v = lambda name, *subs, append="": scenario(d, name, *subs, append=append)  # noqa: E731
    cases: list[Case] = []
    add = cases.append

    # kind 1: a user's mistake must not be an internal error, and is found before the work
    base = v("base.yaml")
    add(Case(1, "run --seed -5", ["run", base, "--seed", "-5"], ("--seed", "-5")))
    add(Case(1, "explain --seed -1", ["explain", base, "--seed", "-1"], ("--seed", "-1")))
    add(Case(1, "compare --seed 2**70", ["compare", base, "--seed", str(2**70)], ("--seed",)))
    add(Case(1, "compare --jobs 100000", ["compare", base, "--jobs", "100000"], ("--jobs", "worker processes")))
    add(Case(1, "spread --ticks -3", ["spread", "bn.yaml", "--ticks", "-3"], ("--ticks", "-3")))
    add(Case(1, "run --out onto a file", ["run", base, "--out", "taken.txt"], ("taken.txt", "--out", "file")))
    add(Case(1, "compare --out under a file", ["compare", base, "--out", "taken.txt/res"],
             ("taken.txt", "--out", "not a directory")))
    add(Case(1, "draw --out onto a folder", ["draw", "bn.yaml", "--out", "a_folder"],
             ("a_folder", "--out")))
    add(Case(1, "robot max_speed .inf", ["run", v("k1_max_speed.yaml", ("max_speed: 0.1", "max_speed: .inf"))],
             ("k1_max_speed.yaml", "robot.max_speed", "finite")))
    add(Case(1, "goal x .nan", ["run", v("k1_goal_nan.yaml", ("goal: {x: 1.05", "goal: {x: .nan"))],
             ("k1_goal_nan.yaml", "goal.x", "nan")))
    add(Case(1, "noise .nan", ["validate", v("k1_noise.yaml", ("noise: 0.04", "noise: .NaN"))],
             ("k1_noise.yaml", "noise", "nan")))
    add(Case(1, "light gain .inf", ["run", v("k1_gain.yaml", append="sensors:\n  light: {params: {gain: .inf}}\n")],
             ("k1_gain.yaml", "sensors.light.params.gain", "inf")))
    add(Case(1, "ir rays 0", ["run", v("k1_rays0.yaml", append="sensors:\n  ir: {params: {rays: 0}}\n")],
             ("k1_rays0.yaml", "sensors.ir.params", "rays")))
    add(Case(1, "huge perception window", ["run", v("k1_window.yaml", append="  perception_params: {window: 100000000}\n")],
             ("k1_window.yaml", "controller.perception_params.window", "100000000")))

    # kind 2: unbounded work or memory
    bomb = "".join(f"l{i}: &l{i} [" + ", ".join([f"*l{i - 1}" if i else "x"] * 12) + "]\n" for i in range(8))
    add(Case(2, "alias bomb in a network", ["validate", network(d, "k2_bomb_bayes.yaml", bomb + "nodes: *l7\n")],
             ("k2_bomb_bayes.yaml", "aliases", "YAML nodes")))
    merge = "m0: &m0 {a: 1, b: 2, c: 3, d: 4}\n" + "".join(
        f"m{i}: &m{i} {{<<: [" + ", ".join([f"*m{i - 1}"] * 12) + f"], k{i}: 1}}\n" for i in range(1, 8))
    add(Case(2, "merge-key bomb", ["validate", network(d, "k2_merge_bomb.yaml", merge + "name: x\n")],
             ("k2_merge_bomb.yaml", "aliases", "YAML nodes")))
    add(Case(2, "recursive alias", ["validate", network(d, "k2_recursive.yaml", "name: &n [a, *n]\n")],
             ("k2_recursive.yaml", "recursive alias")))
    add(Case(2, "/dev/urandom as a scenario", ["validate", "/dev/urandom"], ("/dev/urandom", "character device")))
    add(Case(2, "FIFO as the Bayesian network", ["validate", v("k2_fifo.yaml", ("bayesian_network: bayes.yaml",
                                                                               "bayesian_network: pipe.yaml"))],
             ("pipe.yaml", "FIFO"), setup=lambda p: os.mkfifo(p / "pipe.yaml")))
    add(Case(2, "5 MB file", ["validate", network(d, "k2_big.yaml", "name: big\n" + "# " + "x" * 5_000_000 + "\n")],
             ("k2_big.yaml", "file size", "BAYESARB_MAX_FILE_BYTES")))
    add(Case(2, "time_limit 50000", ["run", v("k2_long.yaml", ("time_limit: 4", "time_limit: 50000"))],
             ("k2_long.yaml", "time_limit", "ticks per episode")))
    add(Case(2, "control_step 1e-6", ["compare", v("k2_step.yaml", ("time_limit: 4", "time_limit: 4\ncontrol_step: 1.0e-6"))],
             ("k2_step.yaml", "time_limit", "ticks per episode")))
    add(Case(2, "physics_step 1e-8", ["validate", v("k2_phys.yaml", ("time_limit: 4", "time_limit: 4\nphysics_step: 1.0e-8"))],
             ("k2_phys.yaml", "physics_step", "physics steps")))
    pos = ", ".join(f"[{0.05 + (i % 100) * 0.011:.3f}, {0.05 + (i // 100) * 0.018:.3f}]" for i in range(5000))
    add(Case(2, "5000 fixed positions", ["validate", v("k2_pos.yaml", ("positions: [[0.6, 0.5], [0.4, 0.8]]",
                                                                     f"positions: [{pos}]"))],
             ("k2_pos.yaml", "static_obstacles.positions", "fixed positions")))
    walls = ", ".join("[[0.1, 0.1], [0.2, 0.2]]" for _ in range(2000))
    add(Case(2, "2000 inner walls", ["validate", v("k2_walls.yaml", ("arena: {width: 1.2, height: 1.0}",
                                                                    f"arena: {{width: 1.2, height: 1.0, walls: [{walls}]}}"))],
             ("k2_walls.yaml", "arena.walls", "fixed positions")))
    states = ", ".join(f"s{i}" for i in range(5000))
    add(Case(2, "a node with 5000 states", ["validate", network(
        d, "k2_states.yaml", f"nodes:\n  - name: rain\n    states: [{states}]\n    cpt: [1]\n")],
        ("k2_states.yaml", "nodes[0] (rain).states", "node states")))
    nodes = "".join(f"  - {{name: n{i}, states: [a], cpt: [1.0]}}\n" for i in range(3000))
    add(Case(2, "3000 nodes", ["validate", network(d, "k2_nodes.yaml", "nodes:\n" + nodes)],
             ("k2_nodes.yaml", "nodes", "network nodes")))
    par = "".join(f"  - {{name: p{i}, states: [a, b, c], cpt: [0.3, 0.3, 0.4]}}\n" for i in range(13))
    add(Case(2, "3^14 CPT cells", ["validate", network(d, "k2_cells.yaml", "nodes:\n" + par + "  - name: c\n"
                                                      "    states: [a, b, c]\n    parents: [" + ", ".join(
                                                          f"p{i}" for i in range(13)) + "]\n    cpt: []\n")],
             ("k2_cells.yaml", "nodes[13] (c).cpt", "CPT cells")))
    add(Case(2, "spread --ticks 10**9", ["spread", "bn.yaml", "--ticks", str(10**9)], ("--ticks", "spread ticks")))
    add(Case(2, "engines compare --repeats 10**9", ["engines", "compare", "bayes.yaml", "--repeats", str(10**9)],
             ("--repeats", "timed repeats")))
    add(Case(2, "expect.trials 10**8", ["validate", v("k2_trials.yaml", append="expect: {trials: 100000000}\n")],
             ("k2_trials.yaml", "expect.trials", "trials per command")))

    # kind 3: nonsense accepted
    add(Case(3, "seed: on", ["validate", v("k3_seed_on.yaml", ("seed: 3", "seed: on"))], ("k3_seed_on.yaml", "seed", "'on'")))
    add(Case(3, "seed: true", ["validate", v("k3_seed_true.yaml", ("seed: 3", "seed: true"))],
             ("k3_seed_true.yaml", "seed", "True")))
    add(Case(3, "seed: 1.5", ["validate", v("k3_seed_float.yaml", ("seed: 3", "seed: 1.5"))],
             ("k3_seed_float.yaml", "seed", "1.5")))
    add(Case(3, "count: yes", ["validate", v("k3_count.yaml", ("  radius: 0.03", "  radius: 0.03\n  count: yes"))],
             ("k3_count.yaml", "static_obstacles.count", "'yes'")))
    add(Case(3, "moving heading .inf", ["validate", v("k3_heading.yaml", ("heading: 3.0}", "heading: .inf}"))],
             ("k3_heading.yaml", "moving_obstacles[0].start.heading", "inf")))
    add(Case(3, "arena height 1e308", ["validate", v("k3_arena.yaml", ("height: 1.0}", "height: 1.0e308}"))],
             ("k3_arena.yaml", "arena.height", "1e+308")))
    add(Case(3, "light_height .inf", ["validate", v("k3_light.yaml", ("radius: 0.1}", "radius: 0.1, light_height: .inf}"))],
             ("k3_light.yaml", "goal.light_height", "inf")))
    add(Case(3, "robot start on the 2nd obstacle", ["validate", v("k3_on2.yaml", ("start: {x: 0.12, y: 0.12, heading: 0.5}",
                                                                             "start: {x: 0.32, y: 0.31, heading: 0.5}"))],
             ("k3_on2.yaml", "moving_obstacles[1].start", "overlaps the robot's start")))
    add(Case(3, "two obstacles on one spot", ["validate", v("k3_pair.yaml", ("start: {x: 0.3, y: 0.3, heading: 1.0}",
                                                                        "start: {x: 0.82, y: 0.21, heading: 1.0}"))],
             ("k3_pair.yaml", "moving_obstacles[1].start", "overlaps the start of moving_obstacles[0]")))
    add(Case(3, "start region inside the goal", ["validate", v("k3_region_goal.yaml", (
        "start: {x: 0.12, y: 0.12, heading: 0.5}", "start: {x: [1.02, 1.08], y: [0.82, 0.88]}"))],
        ("k3_region_goal.yaml", "robot.start", "inside the goal area")))
    add(Case(3, "goal inside a big cylinder", ["validate", v("k3_goal_cyl.yaml", (
        "positions: [[0.6, 0.5], [0.4, 0.8]]", "positions: [[0.6, 0.5], {x: 1.0, y: 0.8, radius: 0.08}]"))],
        ("k3_goal_cyl.yaml", "goal", "inside static obstacle cylinder1")))
    add(Case(3, "unknown sensor 'lights'", ["validate", v("k3_sensor.yaml", append="sensors:\n  lights: {noise: 0.1}\n")],
             ("k3_sensor.yaml", "sensors.lights", "'lights'", "did you mean 'light'")))
    add(Case(3, "behaviors_present typo", ["validate", v("k3_present.yaml", append="expect: {behaviors_present: [go_stright]}\n")],
             ("k3_present.yaml", "expect.behaviors_present[0]", "'go_stright'")))
    bn = (OK / "bn.yaml").read_text().replace("preconditions: [nothing]", "preconditions: [nothin]")
    network(d, "k3_bn.yaml", bn)
    add(Case(3, "precondition typo", ["validate", v("k3_pre.yaml", ("behavior_network: bn.yaml", "behavior_network: k3_bn.yaml"))],
             ("k3_bn.yaml", "modules[1].preconditions[0]", "'nothin'", "k3_pre.yaml")))
    network(d, "k3_rev.yaml", KHEPERA_BAYES.replace("states: [approach, go_away]", "states: [go_away, approach]"))
    add(Case(3, "evidence states reversed", ["validate", v("k3_rev_sc.yaml", ("bayesian_network: bayes.yaml",
                                                                         "bayesian_network: k3_rev.yaml"))],
             ("k3_rev.yaml", "nodes[0] (distance_of_obstacles).states", "another order", "k3_rev_sc.yaml")))
    network(d, "k3_other.yaml", KHEPERA_BAYES.replace("states: [front2left, left, rear2left, none]\n    cpt: [0.25, 0.25, 0.25, 0.25]",
                                                      "states: [front2left, left, none]\n    cpt: [0.3, 0.3, 0.4]"))
    add(Case(3, "evidence node with other states", ["run", v("k3_other_sc.yaml", ("bayesian_network: bayes.yaml",
                                                                             "bayesian_network: k3_other.yaml"))],
             ("k3_other.yaml", "nodes[1] (left_object).states", "other states")))

    # kind 4: the right file and key path
    add(Case(4, "perception param typo", ["run", v("k4_perc.yaml", append="  perception_params: {softnes: 10}\n")],
             ("k4_perc.yaml", "controller.perception_params.softnes", "did you mean 'softness'")))
    add(Case(4, "light param typo", ["validate", v("k4_light.yaml", append="sensors:\n  light: {params: {gian: 2}}\n")],
             ("k4_light.yaml", "sensors.light.params.gian", "did you mean 'gain'")))
    add(Case(4, "engine option typo", ["run", v("k4_engine.yaml", append="  engine_options: {cache: true, cahce: false}\n")],
             ("k4_engine.yaml", "controller.engine_options.cahce", "did you mean 'cache'")))
    add(Case(4, "wander param typo", ["validate", v("k4_motion.yaml", ("start: {x: 0.3, y: 0.3, heading: 1.0}",
                                                                     "start: {x: 0.3, y: 0.3, heading: 1.0}\n    params: {sense_rang: 0.2}"))],
             ("k4_motion.yaml", "moving_obstacles[1].params.sense_rang", "did you mean 'sense_range'")))
    add(Case(4, "parameters.xi negative", ["validate", v("k4_xi.yaml", append="  parameters: {xi: -1}\n")],
             ("k4_xi.yaml", "controller.parameters.xi", ">= 0")))
    add(Case(4, "behavior param typo", ["validate", v("k4_beh.yaml", append="  behavior_params: {turn_left: {spinn: 0.3}}\n")],
             ("k4_beh.yaml", "controller.behavior_params.turn_left", "spinn")))
    add(Case(4, "behavior param out of range", ["validate", v("k4_beh2.yaml", append="  behavior_params: {turn_left: {spin: 7}}\n")],
             ("k4_beh2.yaml", "controller.behavior_params.turn_left.spin", "7")))
    add(Case(4, "empty states of a named node", ["validate", network(
        d, "k4_states.yaml", "nodes:\n  - {name: rain, states: [a, b], cpt: [0.5, 0.5]}\n"
        "  - {name: sprinkler, states: [], cpt: []}\n")], ("k4_states.yaml", "nodes[1] (sprinkler).states")))
    add(Case(4, "null state name", ["validate", network(
        d, "k4_null.yaml", "nodes:\n  - {name: rain, states: [a, ~], cpt: [0.5, 0.5]}\n")],
        ("k4_null.yaml", "nodes[0] (rain).states[1]", "None")))
    add(Case(4, "region left of the arena", ["validate", v("k4_region.yaml", ("  radius: 0.03",
                                                                            "  radius: 0.03\n  count: 1\n  region: {x: [-0.5, 0.3], y: [0.2, 0.4]}"))],
             ("k4_region.yaml", "static_obstacles.region", "outside")))
    add(Case(4, "Bayesian network is a directory", ["validate", v("k4_dir.yaml", ("bayesian_network: bayes.yaml",
                                                                               "bayesian_network: a_folder"))],
             ("k4_dir.yaml", "controller.bayesian_network", "directory")))
    text = (OK / "bayes.yaml").read_text()
    add(Case(4, "UTF-16 LE without BOM", ["validate", network(d, "k4_u16le.yaml", text, "utf-16-le")],
             ("k4_u16le.yaml", "UTF-16", "UTF-8")))
    add(Case(4, "UTF-16 BE with BOM", ["infer", network(d, "k4_u16be.yaml", "\ufeff" + text, "utf-16-be")],
             ("k4_u16be.yaml", "UTF-16", "UTF-8")))
    add(Case(4, "UTF-32", ["validate", network(d, "k4_u32.yaml", text, "utf-32")], ("k4_u32.yaml", "UTF-32")))
    add(Case(4, "Latin-1 network", ["validate", network(d, "k4_latin1.yaml", "# café\n" + text, "latin-1")],
             ("k4_latin1.yaml", "not UTF-8", "line 1")))
    add(Case(4, "near_sensors out of range", ["validate", v("k4_near.yaml", append="  perception_params: {near_sensors: [2, 9]}\n")],
             ("k4_near.yaml", "controller.perception_params", "near_sensors")))
    add(Case(4, "aperture 720", ["validate", v("k4_aperture.yaml", append="sensors:\n  ir: {params: {aperture_deg: 720}}\n")],
             ("k4_aperture.yaml", "sensors.ir.params.aperture_deg", "720")))
    add(Case(4, "a valid merge key in a network", ["validate", network(
        d, "k4_merge_ok.yaml", "nodes:\n  - &n {name: a, states: [x, y], cpt: [0.5, 0.5]}\n  - {<<: *n, name: b}\n")],
        ("OK",), code=0))
    add(Case(4, "on/off states are strings", ["infer", network(
        d, "k4_onoff.yaml", "nodes:\n  - {name: lamp, states: [on, off], cpt: [0.25, 0.75]}\n"), "--evidence", "lamp=off"],
        ("evidence: lamp=off",), code=0))

    # more, written without looking at the loaders again
    add(Case(3, "time_limit as a string", ["validate", v("m_tl_str.yaml", ("time_limit: 4", 'time_limit: "60"'))],
             ("m_tl_str.yaml", "time_limit", "'60'")))
    add(Case(3, "a robot larger than the arena", ["validate", v("m_big_robot.yaml", ("  max_speed: 0.1", "  max_speed: 0.1\n  diameter: 5"))],
             ("m_big_robot.yaml", "robot.start", "outside the arena")))
    add(Case(3, "a goal area covering the start", ["validate", v("m_goal_huge.yaml", ("goal: {x: 1.05, y: 0.85, radius: 0.1}",
                                                                               "goal: {x: 1.05, y: 0.85, radius: 5}"))],
             ("m_goal_huge.yaml", "robot.start", "goal area")))
    add(Case(2, "50 big obstacles in a small pen", ["validate", v("m_crowd.yaml", ("goal: {x: 1.05", "  - {count: 50, diameter: 0.4}\ngoal: {x: 1.05"))],
             ("m_crowd.yaml", "moving_obstacles[2].start", "too crowded")))
    add(Case(1, "sensor noise 2", ["validate", v("m_noise2.yaml", append="sensors:\n  ir: {noise: 2}\n")],
             ("m_noise2.yaml", "sensors.ir.noise", "2")))
    add(Case(4, "noise given twice to a sensor", ["validate", v("m_noise_twice.yaml", append="sensors:\n  ir: {params: {noise: 0.5}}\n")],
             ("m_noise_twice.yaml", "sensors.ir.params.noise", "sensors.ir.noise")))
    add(Case(4, "near_sensors a string", ["validate", v("m_near_str.yaml", append="  perception_params: {near_sensors: abc}\n")],
             ("m_near_str.yaml", "controller.perception_params.near_sensors", "'abc'")))
    add(Case(4, "numeric state names", ["validate", network(d, "m_num_states.yaml", "nodes:\n  - {name: n, states: [1, 2], cpt: [0.5, 0.5]}\n")],
             ("m_num_states.yaml", "nodes[0] (n).states[0]", "quote")))
    add(Case(2, "/dev/null as the behavior network", ["validate", v("m_devnull.yaml", ("behavior_network: bn.yaml",
                                                                                   "behavior_network: /dev/null"))],
             ("m_devnull.yaml", "/dev/null", "character device")))
    add(Case(2, "a symlink to /dev/zero", ["validate", "zero_link.yaml"], ("zero_link.yaml", "character device"),
             setup=lambda p: os.symlink("/dev/zero", p / "zero_link.yaml")))
    add(Case(1, "--seed 1e3", ["run", base, "--seed", "1e3"], ("--seed", "1e3")))
    add(Case(1, "--trials 0x10", ["compare", base, "--trials", "0x10"], ("--trials", "0x10")))
    add(Case(1, "plot --out under a file", ["plot", "res_ok2", "--out", "taken.txt/figs"], ("taken.txt", "--out")))
    finished(d, "res_ok2")
    weird = d / "res_dir_summary"
    weird.mkdir()
    (weird / "summary.json").mkdir()
    add(Case(5, "summary.json is a directory", ["plot", "res_dir_summary"], ("res_dir_summary", "summary.json")))

    # names, keys and links the loaders took for granted
    add(Case(3, "escape sequence in a state name", ["validate", network(
        d, "n_ctl_state.yaml", 'nodes:\n  - {name: rain, states: ["a\\e[2J", b], cpt: [0.5, 0.5]}\n')],
        ("n_ctl_state.yaml", "nodes[0] (rain).states[0]", "control character")))
    add(Case(3, "escape sequence in a module name", ["validate", network(
        d, "n_ctl_bn.yaml", (OK / "bn.yaml").read_text().replace("name: go_straight", 'name: "go\\e[1m"\n    behavior: go_straight'))],
        ("n_ctl_bn.yaml", "modules[1].name", "control character")))
    add(Case(4, "integer key under sensors", ["validate", v("n_int_key.yaml", append="sensors:\n  3: {noise: 0.1}\n")],
             ("n_int_key.yaml", "sensors.3:", "a key must be a string")))
    add(Case(1, "extends a symlink loop", ["validate", network(d, "n_ext_loop.yaml", "extends: n_loop.yaml\n")],
             ("n_ext_loop.yaml", "extends", "symbolic link loop"), setup=lambda p: os.symlink("n_loop.yaml", p / "n_loop.yaml")))
    add(Case(1, "extends a module's resource", ["validate", network(d, "n_ext_os.yaml", "extends: 'os:x'\n")],
             ("n_ext_os.yaml", "extends", "'os' is a module, not a package")))

    # kind 5: folders that lie
    res = finished(d, "res_incomplete")
    (res / "INCOMPLETE").write_text("interrupted\n")
    add(Case(5, "plot an incomplete folder", ["plot", "res_incomplete"], ("res_incomplete", "incomplete")))
    partial = d / "res_partial"
    partial.mkdir()
    (partial / "trials.jsonl").write_text("{}\n")
    add(Case(5, "plot a folder without summary", ["plot", "res_partial"], ("res_partial", "summary.json")))
    finished(d, "res_ok")
    add(Case(5, "plot --same-direction missing", ["plot", "res_ok", "--same-direction", "nope"], ("nope", "not found")))
    bad = finished(d, "res_bad_other")
    (bad / "INCOMPLETE").write_text("x\n")
    add(Case(5, "plot --same-direction incomplete", ["plot", "res_ok", "--same-direction", "res_bad_other"],
             ("res_bad_other", "incomplete")))
    return cases


def run_case(case: Case, folder: Path) -> Case:
    if case.setup is not None:
        case.setup(folder)
    proc = subprocess.run([sys.executable, "-c", MEASURE, str(folder), *case.argv], capture_output=True, text=True,
                          timeout=120)
    case.result = json.loads(proc.stdout)
    return case


def verdict(case: Case, folder: Path) -> list[str]:
    r = case.result
    problems = []
    if r["code"] != case.code:
        problems.append(f"exit {r['code']}, expected {case.code}")
    message = r["message"]
    for fragment in case.fragments:
        if fragment not in message:
            problems.append(f"{fragment!r} missing")
    if "Traceback" in message or "internal error" in message:
        problems.append("traceback or internal error")
    if r["wall"] >= 10:
        problems.append(f"took {r['wall']:.1f} s")
    if r["peak_kib"] >= 500 * 1024:
        problems.append(f"peak {r['peak_kib'] / 1024:.0f} MiB")
    if case.kind == 5 and list(folder.glob("res_*/*.png")):
        problems.append("a figure was written")
    return problems


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--jobs", type=int, default=2)
    parser.add_argument("-v", "--verbose", action="store_true")
    args = parser.parse_args()
    folder = Path(tempfile.mkdtemp(prefix="bayesarb-hostile-"))
    try:
        cases = build_cases(folder)
        with ThreadPoolExecutor(args.jobs) as pool:
            done = list(pool.map(lambda c: run_case(c, folder), cases))
        passed = 0
        by_kind: dict[int, list[int]] = {}
        for case in done:
            problems = verdict(case, folder)
            ok = not problems
            passed += ok
            by_kind.setdefault(case.kind, [0, 0])
            by_kind[case.kind][0] += ok
            by_kind[case.kind][1] += 1
            if args.verbose or not ok:
                first = case.result["message"].strip().splitlines()[-1:] or [""]
                print(f"{'PASS' if ok else 'FAIL'}  kind {case.kind}  {case.name}: {'; '.join(problems) or 'ok'}"
                      f"  [{case.result['wall']:.1f} s, {case.result['peak_kib'] / 1024:.0f} MiB]  {first[0][:220]}")
        kinds = ", ".join(f"kind {k}: {p}/{n}" for k, (p, n) in sorted(by_kind.items()))
        worst_wall = max(c.result["wall"] for c in done)
        worst_mem = max(c.result["peak_kib"] for c in done) / 1024
        print(f"\n{passed}/{len(done)} held-out cases pass ({100 * passed / len(done):.0f}%); {kinds}; "
              f"slowest {worst_wall:.1f} s, largest {worst_mem:.0f} MiB")
        return 0 if passed == len(done) else 1
    finally:
        shutil.rmtree(folder, ignore_errors=True)


if __name__ == "__main__":
    sys.exit(main())
