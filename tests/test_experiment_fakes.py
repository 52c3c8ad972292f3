"""Synthetic episodes with the exact structure :mod:`bayesarb.control` produces.

``FakeController`` stands in for :class:`bayesarb.control.Controller` in tests of
``compare``, ``plot`` and ``explain``: its summaries and trace rows carry the same keys,
and its outcome depends only on (arm, seed), so ordering and seeding can be checked
without the worlds and networks. The tests at the bottom keep the fake honest: they
compare its keys with the real control loop's whenever a real scenario can run.
"""

from __future__ import annotations

import math
from collections import Counter
from pathlib import Path
from typing import Any

import numpy as np
import pytest

from bayesarb.control import EpisodeResult

REPO = Path(__file__).resolve().parent.parent
SUMMARY_KEYS = ["scenario", "seed", "arm", "world", "engine", "outcome", "collided_with", "ticks", "time_s",
                "path_length_m", "min_clearance_m", "avoidances", "behaviors"]
ROW_KEYS = ["tick", "time", "pose", "obstacles", "readings", "propositions", "evidence", "posteriors", "bias",
            "effects", "record", "selected", "running", "command", "events"]
MODULES = ["go_straight", "turn_left", "turn_right", "follow_light"]
COMPONENTS = ["state", "goals", "protected", "backward", "forward", "conflictor", "decay_factor", "bias"]
SUCCESS_P = {"baseline": 0.5, "proposed": 0.9}

SCENARIO_YAML = """\
name: fake-pen
world: kinematic
seed: 11
arena: {width: 1.0, height: 1.0, walls: [[[0.5, 0.0], [0.5, 0.2]]]}
static_obstacles: {radius: 0.03, positions: [[0.3, 0.7], [0.7, 0.3]], count: 2}
moving_obstacles:
  - {name: obstacle, count: 2, speed: 0.08}
goal: {x: 0.85, y: 0.85, radius: 0.15}
robot: {start: {x: [0.1, 0.4], y: [0.1, 0.4]}}
time_limit: 20
controller:
  behavior_network: bn.yaml
  bayesian_network: bayes.yaml
"""


def write_fake_scenario(folder: Path, text: str = SCENARIO_YAML) -> Path:
    """A loadable scenario file (the referenced network files only need to exist)."""
    folder.mkdir(parents=True, exist_ok=True)
    (folder / "bn.yaml").write_text("name: fake\n")
    (folder / "bayes.yaml").write_text("name: fake\n")
    path = folder / "scenario.yaml"
    path.write_text(text)
    return path


class FakeController:
    """Deterministic synthetic episodes; outcome and trace depend on (arm, seed) only."""

    built: list[str] = []  # arms built in this process (to check reuse)

    def __init__(self, scenario: Any, arm: str = "proposed", host: Any = None) -> None:
        self.scenario = scenario
        self.arm = arm
        self.runs = 0
        FakeController.built.append(arm)

    def close(self) -> None:
        pass

    def run(self, seed: int, trace: bool = False, on_tick: Any = None, truth: bool = False) -> EpisodeResult:
        self.runs += 1
        s = self.scenario
        arm_index = 0 if self.arm == "baseline" else 1
        # the outcome depends on the seed alone through a shared uniform, so arms are paired
        u = np.random.default_rng([int(seed), 99]).random()
        rng = np.random.default_rng([int(seed), arm_index])
        if u < SUCCESS_P[self.arm]:
            outcome, other = "success", None
        else:
            outcome = "collision" if rng.random() < 0.8 else "timeout"
            other = ["wall:north", "cylinder:1", "robot:obstacle2"][int(rng.integers(3))] if outcome == "collision" else None
        n_ticks = int(rng.integers(25, 60))
        x, y, h = 0.2 + 0.1 * rng.random(), 0.2 + 0.1 * rng.random(), math.atan2(0.6, 0.6)
        obstacles = {"obstacle1": [0.8, 0.2, math.pi / 2], "obstacle2": [0.2, 0.8, 0.0]}
        rows: list[dict[str, Any]] = []
        counts: Counter[str] = Counter()
        running = None
        path = 0.0
        avoidances = 0
        turn = "turn_left" if arm_index else "turn_right"
        for t in range(n_ticks):
            near = 15 <= t < 22
            props = ["near_obstacle", "shade_area"] if near else (["nothing", "near_light"] if t > 40 else ["nothing"])
            selected = (turn if t == 15 else None) if near else ("go_straight" if t in (0, 22) else
                                                                  ("follow_light" if t == 41 else None))
            if selected in ("turn_left", "turn_right") and selected != running:
                avoidances += 1
            running = selected or running
            counts[running] += 1
            h += {"turn_left": 0.2, "turn_right": -0.2}.get(running, 0.0)
            nx, ny = x + 0.012 * math.cos(h), y + 0.012 * math.sin(h)
            path += math.hypot(nx - x, ny - y)
            x, y = nx, ny
            for o in obstacles.values():
                o[0] += 0.008 * math.cos(o[2])
                o[1] += 0.008 * math.sin(o[2])
            activation = {m: round(10.0 + 5 * k + (30.0 if m == running else 0.0), 3) for k, m in enumerate(MODULES)}
            executable = {"go_straight": not near, "turn_left": near, "turn_right": near, "follow_light": t > 40}
            components = {m: {c: round(0.1 * (k + 1) * (j + 1), 4) for j, c in enumerate(COMPONENTS)}
                          for k, m in enumerate(MODULES)}
            gate = near and arm_index == 1
            effects = [{"node": "left_turn", "gate": gate, "most_probable": "yes" if gate else "no",
                        "module": "turn_left" if gate else None, "posterior": {"yes": 0.7 if gate else 0.2,
                                                                                "no": 0.3 if gate else 0.8}}]
            bias = {m: (30.0 if gate and m == "turn_left" else 0.0) for m in MODULES} if arm_index else {}
            last = t == n_ticks - 1
            events = []
            if last and outcome == "collision":
                events = [{"kind": "collision", "body": "robot", "other": other}]
            elif last and outcome == "success":
                events = [{"kind": "goal", "body": "robot", "other": ""}]
            elif last:
                events = [{"kind": "timeout", "body": "robot", "other": ""}]
            row = {
                "tick": t,
                "time": round(0.1 * (t + 1), 6),
                "pose": [x, y, h],
                "obstacles": {k: list(v) for k, v in obstacles.items()},
                "readings": {"ir": [round(float(v), 6) for v in rng.random(8) * 1023], "light": [0.1] * 8},
                "propositions": sorted(props),
                "evidence": {"hard": {"previous_behavior": "go_straight"}, "soft": {"distance0": [0.3, 0.7]}},
                "posteriors": {"left_turn": [0.7, 0.3]} if arm_index else None,
                "bias": bias,
                "effects": effects if arm_index else [],
                "record": {"tick": t + 1, "activation": activation, "components": components,
                           "executable": executable, "theta": 45.0 if selected else 40.5, "selected": selected},
                "selected": selected,
                "running": running,
                "command": [0.1, 0.1],
                "events": events,
            }
            if trace:
                rows.append(row)
            if on_tick is not None:
                on_tick(row)
        summary = {
            "scenario": s.name, "seed": int(seed), "arm": self.arm, "world": s.world,
            "engine": s.controller.engine if arm_index else None, "outcome": outcome, "collided_with": other,
            "ticks": n_ticks, "time_s": round(0.1 * n_ticks, 6), "path_length_m": round(path, 6),
            "min_clearance_m": round(0.05 + 0.1 * rng.random(), 6), "avoidances": avoidances,
            "behaviors": dict(sorted(counts.items())),
        }
        return EpisodeResult(summary, rows, [])


def fake_factory(scenario: Any, arm: str) -> FakeController:
    return FakeController(scenario, arm)


# -- keeping the fake honest ----------------------------------------------------------------


def test_fake_has_the_documented_keys(tmp_path: Path) -> None:
    from bayesarb.scenario import load_scenario

    sc = load_scenario(write_fake_scenario(tmp_path))
    res = FakeController(sc, "proposed").run(3, trace=True)
    assert list(res.summary) == SUMMARY_KEYS
    assert all(list(r) == ROW_KEYS for r in res.trace)
    assert res.summary["ticks"] == len(res.trace)
    assert sum(res.summary["behaviors"].values()) == len(res.trace)


def test_fake_matches_the_real_control_loop() -> None:
    """Once the paper scenario runs, the real summary and rows must have the fake's keys."""
    path = REPO / "scenarios" / "paper.yaml"
    if not path.is_file():
        pytest.skip("scenarios/paper.yaml not there yet")
    from bayesarb.control import Controller
    from bayesarb.scenario import load_scenario

    from bayesarb.errors import UnknownNameError

    sc = load_scenario(path).with_overrides(time_limit=1.0)
    try:
        c = Controller(sc, "proposed")
    except (UnknownNameError, ImportError) as exc:  # a built-in plugin not there yet
        pytest.skip(f"the paper scenario cannot run yet: {exc}")
    try:
        res = c.run(sc.seed, trace=True)
    finally:
        c.close()
    assert list(res.summary) == SUMMARY_KEYS
    assert list(res.trace[0]) == ROW_KEYS
    assert set(res.trace[0]["record"]) == {"tick", "activation", "components", "executable", "theta", "selected"}
    for e in res.trace[0]["effects"]:
        assert set(e) == {"node", "gate", "most_probable", "module", "posterior"}
