"""Sweep files, their points and seeds, results folders, resuming and interruptions."""

from __future__ import annotations

import itertools
import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path
from typing import Any

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

from bayesarb import experiment
from bayesarb.cli import main
from bayesarb.executors import Job, LocalExecutor, Trial
from bayesarb.experiment import trial_seeds, wilson_interval
from bayesarb.sweep import load_sweep, parse_key_path, point_seed, set_key_path
from interrupt import default_ctrl_c

REPO = Path(__file__).resolve().parent.parent
HEAD_ON = REPO / "scenarios" / "head_on.yaml"


def write_sweep(folder: Path, body: str, scenario: Path = HEAD_ON) -> Path:
    folder.mkdir(parents=True, exist_ok=True)
    path = folder / "sweep.yaml"
    path.write_text(f"scenario: {scenario}\n" + body)
    return path


SMALL = """\
name: small
trials: 3
seed: 4
grid:
  moving_obstacles[0].speed: [0.03, 0.06]
  noise: {from: 0.0, to: 0.1, num: 2}
"""


def read_lines(folder: Path) -> list[dict[str, Any]]:
    return [json.loads(line) for line in (folder / "trials.jsonl").read_text().splitlines()]


def keyed(rows: list[dict[str, Any]]) -> dict[tuple[int, str, int], dict[str, Any]]:
    out = {}
    for r in rows:
        r = {k: v for k, v in r.items() if k != "duration_s"}
        out[(r["point"], r["arm"], r["index"])] = r
    return out


# -- key paths -------------------------------------------------------------------------------


def test_key_paths_parse() -> None:
    assert parse_key_path("noise") == ["noise"]
    assert parse_key_path("moving_obstacles[0].speed") == ["moving_obstacles", 0, "speed"]
    assert parse_key_path("controller.parameters.theta") == ["controller", "parameters", "theta"]
    for bad in ["", "[0]", "a..b", "a.", "a b", "a[x]", "0a", "a[0]b"]:
        with pytest.raises(ValueError):
            parse_key_path(bad)


@given(st.lists(st.one_of(st.from_regex(r"[a-z_][a-z0-9_]{0,6}", fullmatch=True), st.integers(0, 9)),
                min_size=1, max_size=5).filter(lambda p: isinstance(p[0], str)))
def test_key_paths_round_trip(parts: list[Any]) -> None:
    text = "".join(f"[{p}]" if isinstance(p, int) else (f".{p}" if i else p) for i, p in enumerate(parts))
    assert parse_key_path(text) == parts


def test_set_key_path_creates_mappings_and_checks_lists() -> None:
    doc: dict[str, Any] = {"moving_obstacles": [{"speed": 0.1}], "controller": {"behavior_network": "x"}}
    set_key_path(doc, ["controller", "parameters", "theta"], 20)
    set_key_path(doc, ["moving_obstacles", 0, "speed"], 0.2)
    assert doc["controller"]["parameters"] == {"theta": 20} and doc["moving_obstacles"][0]["speed"] == 0.2
    with pytest.raises(ValueError, match="index 3 is out of range"):
        set_key_path(doc, ["moving_obstacles", 3, "speed"], 1)
    with pytest.raises(ValueError, match="not a mapping"):
        set_key_path(doc, ["controller", "behavior_network", "x"], 1)


# -- points and seeds ------------------------------------------------------------------------


def test_grid_points_values_and_seeds(tmp_path: Path) -> None:
    plan = load_sweep(write_sweep(tmp_path, """\
trials: 4
seed: 9
arms: [proposed, baseline]
grid:
  noise: {from: 0.0, to: 0.1, step: 0.05}
  static_obstacles.count: [0, 2]
  controller.parameters.theta: {from: 10, to: 30, num: 2}
"""))
    assert plan.parameters == ["noise", "static_obstacles.count", "controller.parameters.theta"]
    expected = list(itertools.product([0.0, 0.05, 0.1], [0, 2], [10.0, 30.0]))  # first key slowest
    assert [tuple(p.values.values()) for p in plan.points] == expected
    assert plan.total == 12 * 2 * 4 and len(plan.trials()) == plan.total
    for p in plan.points:
        words = np.random.SeedSequence([9, p.index]).generate_state(1, dtype=np.uint32)
        assert p.seed == int(words[0]) % 2**31 == point_seed(9, p.index)
        assert list(p.seeds) == trial_seeds(p.seed, 4)
        sc = plan.scenarios[p.index]
        assert (sc.noise, sc.static_obstacles.count, sc.controller.parameters["theta"]) == tuple(p.values.values())
    # both arms of a point run on the same seeds
    t = plan.trials()
    assert [x.seed for x in t if x.arm == "proposed"] == [x.seed for x in t if x.arm == "baseline"]
    assert plan.reference == "baseline"  # as compare: baseline when it runs, else the first arm


def test_random_points_are_seeded_and_in_range(tmp_path: Path) -> None:
    body = """\
trials: 2
seed: 3
random:
  samples: 25
  ranges:
    noise: {from: 0.01, to: 0.2}
    static_obstacles.count: {from: 0, to: 3, integer: true}
    moving_obstacles[0].motion: [straight, still]
"""
    a = load_sweep(write_sweep(tmp_path / "a", body))
    b = load_sweep(write_sweep(tmp_path / "b", body))
    assert [p.values for p in a.points] == [p.values for p in b.points] and a.hash == b.hash
    counts = [p.values["static_obstacles.count"] for p in a.points]
    assert all(isinstance(c, int) and 0 <= c <= 3 for c in counts) and len(set(counts)) > 1
    assert all(0.01 <= p.values["noise"] <= 0.2 for p in a.points)
    assert {p.values["moving_obstacles[0].motion"] for p in a.points} <= {"straight", "still"}
    c = load_sweep(write_sweep(tmp_path / "c", body.replace("seed: 3", "seed: 4")))
    assert [p.values for p in c.points] != [p.values for p in a.points] and c.hash != a.hash


@pytest.mark.parametrize("body, key, fragment", [
    ("trials: 2\ngrid: {noise: [0.1, 2.0]}\n", "grid.noise", "point 1 (noise = 2)"),
    ("trials: 2\ngrid: {noize: [0.1]}\n", "grid.noize", "unknown key"),
    ("trials: 2\ngrid: {'moving_obstacles[4].speed': [0.1]}\n", "grid.moving_obstacles[4].speed", "out of range"),
    ("trials: 2\ngrid: {'noise..x': [0.1]}\n", "grid.noise..x", "not a key path"),
    ("trials: 2\ngrid: {controller.parameters.thetta: [3]}\n", "grid.controller.parameters.thetta", "thetta"),
    ("trials: 2\ngrid: {controller.parameters.theta: [-5]}\n", "grid.controller.parameters.theta", "theta"),
    ("trials: 2\ngrid: {static_obstacles.count: [1.5]}\n", "grid.static_obstacles.count", "integer"),
    ("trials: 2\ngrid: {noise: {from: 0.2, to: 0.1, num: 3}}\n", "grid.noise", "below 'from'"),
    ("trials: 2\ngrid: {noise: {from: 0.1, to: 0.2}}\n", "grid.noise", "'num'"),
    ("trials: 2\ngrid: {noise: []}\n", "grid.noise", "empty"),
    ("trials: 2\ngrid: {noise: [0.1, 0.2, 0.1]}\n", "grid.noise[2]", "0.1 is listed twice (first at [0])"),
    ("trials: 0\ngrid: {noise: [0.1]}\n", "trials", "greater than or equal to 1"),
    ("trials: 2\n", "", "exactly one of 'grid'"),
    ("trials: 2\ngrid: {noise: [0.1]}\narms: [baseline, propsed]\n", "arms[1]", "did you mean 'proposed'"),
    ("trials: 2\ngrid: {noise: [0.1]}\nreference: other\n", "reference", "is not among the arms"),
    ("trials: 2\ngrid: {noise: [0.1]}\ntrails: 3\n", "trails", "unknown key"),
    ("trials: 2\ngrid: {seed: [1, 2]}\n", "grid.seed", "cannot be swept (the sweep's seed and the trials decide"),
    # each key has its own reason (all four said the seeds decide seeds)
    ("trials: 2\ngrid: {name: [a, b]}\n", "grid.name", "cannot be swept (the sweep file's name names the sweep"),
    ("trials: 2\ngrid: {expect.outcome: [goal]}\n", "grid.expect.outcome", "a sweep checks no expect: block"),
    ("trials: 100000\ngrid: {noise: {from: 0, to: 1, num: 1000}}\n", "trials", "limit"),
    # a number is a number and a boolean a boolean: each of these used to be converted silently
    ("trials: '2'\ngrid: {noise: [0.1]}\n", "trials", "valid integer (got '2')"),
    ("trials: 2.0\ngrid: {noise: [0.1]}\n", "trials", "valid integer (got 2.0)"),
    ("trials: 2\nseed: true\ngrid: {noise: [0.1]}\n", "seed", "true/false is not a number"),
    ("trials: 2\ngrid: {noise: {from: '0.1', to: 0.2, num: 2}}\n", "grid.noise.from", "valid number (got '0.1')"),
    ("trials: 2\ngrid: {noise: {from: 0.1, to: 0.2, num: true}}\n", "grid.noise.num", "true/false is not a number"),
    ("trials: 2\ngrid: {noise: {from: 0, to: 1, num: 2, integer: 'no'}}\n", "grid.noise.integer",
     "unquoted no is a string"),
    ("trials: 2\nrandom: {samples: 2.0, ranges: {noise: {from: 0, to: 0.1}}}\n", "random.samples",
     "valid integer (got 2.0)"),
    # an integer key is a key, not a list index (it read grid[5])
    ("trials: 2\ngrid: {5: [0.1]}\n", "grid.5", "a key must be a string, got 5"),
    # the sweep's name heads its summary and figures: no control character, as a scenario's name
    ('name: "a\\e[2Jb"\ntrials: 2\ngrid: {noise: [0.1]}\n', "name",
     "must not contain a control character ('\\x1b' at position 1)"),
])
def test_bad_sweep_files_exit_2_naming_file_and_key(tmp_path: Path, capsys: pytest.CaptureFixture[str],
                                                    body: str, key: str, fragment: str) -> None:
    path = write_sweep(tmp_path, body)
    assert main(["sweep", str(path), "--dry-run"]) == 2
    err = capsys.readouterr().err
    assert str(path) in err and (f": {key}: " in err if key else True), err
    assert fragment in err and "Traceback" not in err, err


def test_missing_scenario_names_the_key(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    path = write_sweep(tmp_path, "trials: 2\ngrid: {noise: [0.1]}\n", scenario=tmp_path / "nope.yaml")
    assert main(["sweep", str(path), "--dry-run"]) == 2
    assert f"{path}: scenario: scenario file not found" in capsys.readouterr().err


def test_dry_run_prints_points_and_count(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["sweep", str(write_sweep(tmp_path, SMALL)), "--dry-run"]) == 0
    out = capsys.readouterr().out
    assert "4 point(s) x 2 arm(s) x 3 trial(s) = 24 trials" in out
    assert "point   3: moving_obstacles[0].speed = 0.06, noise = 0.1" in out
    assert not (tmp_path / "out").exists()


# -- running ---------------------------------------------------------------------------------


def test_sweep_end_to_end_summary_matches_the_lines(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    sweep = write_sweep(tmp_path, SMALL)
    out = tmp_path / "out"
    assert main(["sweep", str(sweep), "--out", str(out), "--jobs", "2", "--no-progress"]) == 0
    rows = read_lines(out)
    assert len(rows) == 24 and len(keyed(rows)) == 24
    summary = json.loads((out / "summary.json").read_text())
    assert summary["failed"] == 0 and not (out / "INCOMPLETE").exists()
    for point in summary["points"]:
        for arm in ("baseline", "proposed"):
            mine = [r for r in rows if r["point"] == point["point"] and r["arm"] == arm]
            k = sum(r["outcome"] == "success" for r in mine)
            a = point["arms"][arm]
            assert (a["trials"], a["successes"]) == (3, k)
            assert a["ci95"] == pytest.approx(wilson_interval(k, 3), abs=1e-6)
        assert [t["arm"] for t in point["tests"]] == ["proposed"]
    # the same trial in one process: the line's outcome and metrics are the episode's
    plan = load_sweep(sweep)
    r = rows[0]
    episode = experiment.make_controller(plan.scenarios[r["point"]], r["arm"]).run(r["seed"]).summary
    assert episode["outcome"] == r["outcome"] and episode["path_length_m"] == r["metrics"]["path_length_m"]
    # plot: one curve per parameter and a heat map
    assert main(["plot", str(out)]) == 0
    assert {p.name for p in out.glob("sweep_*.png")} == {
        "sweep_moving_obstacles_0_speed.png", "sweep_noise.png", "sweep_moving_obstacles_0_speed__noise.png"}


def test_identical_results_on_one_and_two_processes(tmp_path: Path) -> None:
    plan = load_sweep(write_sweep(tmp_path, SMALL))
    got = {}
    for jobs in (1, 2):
        outcomes = []
        LocalExecutor(jobs).run(plan.job(), plan.trials(), outcomes.append)
        got[jobs] = {o.trial.key: (o.trial.seed, o.summary) for o in outcomes}
    assert got[1] == got[2] and len(got[1]) == plan.total


class _FailsOnOdd:
    """A controller whose odd seeds raise (a plugin bug)."""

    def __init__(self, scenario: Any, arm: str) -> None:
        from test_experiment_fakes import fake_factory

        self.inner = fake_factory(scenario, arm)

    def run(self, seed: int, trace: bool = False, truth: bool = False) -> Any:
        if seed % 2:
            raise RuntimeError(f"boom on {seed}")
        return self.inner.run(seed, trace, truth=truth)


def test_failing_trials_are_recorded_and_the_sweep_goes_on(tmp_path: Path, monkeypatch: pytest.MonkeyPatch,
                                                           capsys: pytest.CaptureFixture[str]) -> None:
    monkeypatch.setattr(experiment, "_default_factory", _FailsOnOdd)
    sweep = write_sweep(tmp_path, SMALL)
    out = tmp_path / "out"
    assert main(["sweep", str(sweep), "--out", str(out), "--jobs", "1", "--no-progress"]) == 0
    rows = read_lines(out)
    bad = [r for r in rows if r["outcome"] == "error"]
    assert len(rows) == 24 and bad and all(r["seed"] % 2 for r in bad)
    assert all(f"boom on {r['seed']}" in r["error"]["message"] for r in bad)
    summary = json.loads((out / "summary.json").read_text())
    assert summary["failed"] == len(bad)
    assert sum(a["failed"] for p in summary["points"] for a in p["arms"].values()) == len(bad)
    assert f"{len(bad)} trial(s) failed" in capsys.readouterr().err


def test_out_holding_a_sweep_needs_resume_and_changed_sweep_is_refused(tmp_path: Path,
                                                                      capsys: pytest.CaptureFixture[str]) -> None:
    sweep = write_sweep(tmp_path, SMALL)
    out = tmp_path / "out"
    assert main(["sweep", str(sweep), "--out", str(out), "--jobs", "1", "--no-progress"]) == 0
    capsys.readouterr()
    assert main(["sweep", str(sweep), "--out", str(out), "--no-progress"]) == 2
    assert "--resume" in capsys.readouterr().err
    # nothing missing: a resume runs no trial and rewrites the same summary
    before = (out / "trials.jsonl").read_text()
    assert main(["sweep", str(sweep), "--out", str(out), "--resume", "--no-progress"]) == 0
    assert (out / "trials.jsonl").read_text() == before
    sweep.write_text(sweep.read_text().replace("trials: 3", "trials: 4"))
    assert main(["sweep", str(sweep), "--out", str(out), "--resume", "--no-progress"]) == 2
    assert "the sweep has changed" in capsys.readouterr().err
    assert (out / "trials.jsonl").read_text() == before


@pytest.mark.parametrize("kind", ["fifo", "folder"])
def test_resume_refuses_unreadable_trials_before_touching_the_folder(kind: str, tmp_path: Path,
                                                                     capsys: pytest.CaptureFixture[str]) -> None:
    # a FIFO as trials.jsonl blocked the resume forever, a folder ended in an internal error; both
    # after the finished sweep's folder was marked incomplete and its summary.json deleted
    sweep = write_sweep(tmp_path, "trials: 1\ngrid: {noise: [0.1]}\n")
    out = tmp_path / "out"
    assert main(["sweep", str(sweep), "--out", str(out), "--jobs", "1", "--no-progress"]) == 0
    capsys.readouterr()
    trials = out / "trials.jsonl"
    trials.unlink()
    os.mkfifo(trials) if kind == "fifo" else trials.mkdir()
    summary = (out / "summary.json").read_text()
    assert main(["sweep", str(sweep), "--out", str(out), "--resume", "--jobs", "1", "--no-progress"]) == 2
    err = capsys.readouterr().err
    assert f"{trials}: is a" in err and "Traceback" not in err and "internal error" not in err, err
    assert (out / "summary.json").read_text() == summary and not (out / "INCOMPLETE").exists()


def test_resume_ignores_a_half_line_and_runs_only_missing_trials(tmp_path: Path) -> None:
    sweep = write_sweep(tmp_path, SMALL)
    full, out = tmp_path / "full", tmp_path / "out"
    assert main(["sweep", str(sweep), "--out", str(full), "--jobs", "1", "--no-progress"]) == 0
    reference = keyed(read_lines(full))
    # a folder as a killed run leaves it: sweep.json, some lines, half a line, the marker
    assert main(["sweep", str(sweep), "--out", str(out), "--jobs", "1", "--no-progress"]) == 0
    lines = (out / "trials.jsonl").read_text().splitlines(keepends=True)
    (out / "trials.jsonl").write_text("".join(lines[:9]) + lines[9][:40])
    (out / "summary.json").unlink()
    (out / "INCOMPLETE").write_text("")
    assert main(["plot", str(out)]) == 2  # incomplete: no figures
    assert main(["sweep", str(sweep), "--out", str(out), "--resume", "--jobs", "2", "--no-progress"]) == 0
    rows = read_lines(out)  # every line parses: the half line was cut off
    assert len(rows) == 24 and keyed(rows) == reference


@pytest.mark.parametrize("damage", [
    lambda r: r.update(metrics=5),  # summarize() ended in an internal error, the summary already removed
    lambda r: r["metrics"].update(behaviors=[1]),
    lambda r: r["metrics"].update(path_length_m="x"),
    lambda r: r["metrics"].update(collided_with=[1]),
    lambda r: r.update(outcome="win"),  # counted as neither success, collision nor timeout
])
def test_resume_runs_again_a_trial_whose_record_is_damaged(damage: Any, tmp_path: Path,
                                                            capsys: pytest.CaptureFixture[str]) -> None:
    sweep = write_sweep(tmp_path, SMALL.replace("trials: 3", "trials: 1"))
    out = tmp_path / "out"
    assert main(["sweep", str(sweep), "--out", str(out), "--jobs", "1", "--no-progress"]) == 0
    reference = keyed(read_lines(out))
    lines = (out / "trials.jsonl").read_text().splitlines()
    row = json.loads(lines[1])
    damage(row)
    lines[1] = json.dumps(row)
    (out / "trials.jsonl").write_text("\n".join(lines) + "\n")
    capsys.readouterr()
    assert main(["sweep", str(sweep), "--out", str(out), "--resume", "--jobs", "1", "--no-progress"]) == 0
    err = capsys.readouterr().err
    assert "ignored 1 unusable line(s)" in err and "a damaged record" in err, err
    rows = read_lines(out)
    assert len(rows) == len(reference) + 1 and keyed(rows[:1] + rows[2:]) == reference
    assert (out / "summary.json").exists() and not (out / "INCOMPLETE").exists()


def _spawn_sweep(args: list[str], **kw: Any) -> subprocess.Popen:
    env = dict(os.environ, PYTHONUNBUFFERED="1")
    return subprocess.Popen([sys.executable, "-m", "bayesarb", "sweep", *args, "--no-progress"],
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, env=env,
                            start_new_session=True, preexec_fn=default_ctrl_c, **kw)


def _wait_for_lines(file: Path, n: int, proc: subprocess.Popen, limit_s: float = 60.0) -> None:
    deadline = time.monotonic() + limit_s
    while time.monotonic() < deadline and proc.poll() is None:
        if file.exists() and file.read_text().count("\n") >= n:
            return
        time.sleep(0.05)
    pytest.fail(f"the sweep did not write {n} lines (exit {proc.poll()})")


BIGGER = SMALL.replace("trials: 3", "trials: 12")  # 96 trials: several seconds on two workers


@pytest.mark.parametrize("how", ["interrupt", "kill"])
def test_interrupted_or_killed_client_then_resume_has_every_trial_once(tmp_path: Path, how: str) -> None:
    sweep = write_sweep(tmp_path, BIGGER)
    out = tmp_path / "out"
    proc = _spawn_sweep([str(sweep), "--out", str(out), "--jobs", "2"])
    _wait_for_lines(out / "trials.jsonl", 10, proc)
    if how == "interrupt":
        sent = time.monotonic()
        os.killpg(proc.pid, signal.SIGINT)  # Ctrl-C reaches the whole foreground group
        _, err = proc.communicate(timeout=30)
        stopped_s = time.monotonic() - sent
        assert proc.returncode == 130, err
        assert "--resume" in err
        print(f"stopped {stopped_s:.2f} s after SIGINT")  # reported, not asserted: timing is the benchmark's
    else:
        os.killpg(proc.pid, signal.SIGKILL)  # the client and its workers, as a crash or reboot would
        proc.communicate(timeout=30)
    assert (out / "INCOMPLETE").exists() and not (out / "summary.json").exists()
    kept = (out / "trials.jsonl").read_text().count("\n")
    assert kept >= 10
    resumed = _spawn_sweep([str(sweep), "--out", str(out), "--resume", "--jobs", "2"])
    _, err = resumed.communicate(timeout=120)
    assert resumed.returncode == 0, err
    assert f"{kept} already recorded" in err or "already recorded" in err
    rows = read_lines(out)
    assert len(rows) == 96 and len(keyed(rows)) == 96  # none lost, none twice
    plan = load_sweep(sweep)
    assert {(r["point"], r["arm"], r["index"], r["seed"]) for r in rows} == {
        (t.point, t.arm, t.index, t.seed) for t in plan.trials()}
    assert json.loads((out / "summary.json").read_text())["trials_total"] == 96


def test_a_killed_worker_process_is_replaced_and_its_trials_rerun(tmp_path: Path) -> None:
    from test_experiment_fakes import fake_factory

    plan = load_sweep(write_sweep(tmp_path, SMALL))
    killed: list[int] = []

    class Killer:
        def __init__(self, scenario: Any, arm: str) -> None:
            self.inner = fake_factory(scenario, arm)

        def run(self, seed: int, trace: bool = False, truth: bool = False) -> Any:
            marker = tmp_path / "killed-once"
            if seed == plan.points[1].seeds[1] and not marker.exists():
                marker.write_text("")
                os.kill(os.getpid(), signal.SIGKILL)  # this worker dies mid-trial, once
            return self.inner.run(seed, trace, truth=truth)

    outcomes = []
    LocalExecutor(2).run(Job(plan.scenarios, Killer), plan.trials(), outcomes.append)
    keys = [o.trial.key for o in outcomes]
    assert (tmp_path / "killed-once").exists() and not killed
    assert len(keys) == len(set(keys)) == plan.total
    assert all(o.error is None for o in outcomes)


def test_plot_pools_points_sharing_a_value() -> None:
    from bayesarb.sweep_plots import pooled_rates

    def arm(k: int, n: int) -> dict[str, int]:
        return {"successes": k, "trials": n}

    summary = {"arms": ["baseline", "proposed"], "points": [
        {"values": {"a": 1, "b": "x"}, "arms": {"baseline": arm(1, 4), "proposed": arm(3, 4)}},
        {"values": {"a": 1, "b": "y"}, "arms": {"baseline": arm(2, 4), "proposed": arm(4, 4)}},
        {"values": {"a": 2, "b": "x"}, "arms": {"baseline": arm(0, 4), "proposed": arm(1, 4)}},
    ]}
    by_a = pooled_rates(summary, ["a"])
    assert by_a["baseline"] == {("1",): (3, 8), ("2",): (0, 4)}
    assert by_a["proposed"] == {("1",): (7, 8), ("2",): (1, 4)}
    by_ab = pooled_rates(summary, ["a", "b"])
    assert by_ab["proposed"][("1", '"y"')] == (4, 4) and len(by_ab["proposed"]) == 3


def test_a_trial_that_kills_every_worker_is_recorded_as_failed(tmp_path: Path) -> None:
    from test_experiment_fakes import fake_factory

    from bayesarb.executors import MAX_WORKER_DEATHS

    plan = load_sweep(write_sweep(tmp_path, SMALL))
    deadly = plan.points[2].seeds[0]

    class Deadly:
        def __init__(self, scenario: Any, arm: str) -> None:
            self.inner, self.arm = fake_factory(scenario, arm), arm

        def run(self, seed: int, trace: bool = False, truth: bool = False) -> Any:
            if seed == deadly and self.arm == "proposed":
                os.kill(os.getpid(), signal.SIGKILL)  # as a segfaulting plugin would
            return self.inner.run(seed, trace, truth=truth)

    outcomes = []
    LocalExecutor(2).run(Job(plan.scenarios, Deadly), plan.trials(), outcomes.append)
    failed = [o for o in outcomes if o.error is not None]
    assert len(outcomes) == len({o.trial.key for o in outcomes}) == plan.total
    assert [(o.trial.seed, o.trial.arm) for o in failed] == [(deadly, "proposed")]
    assert failed[0].error["type"] == "WorkerDied" and f"{MAX_WORKER_DEATHS} times" in failed[0].error["message"]


@pytest.mark.parametrize("signature, command", [("trials.jsonl", "compare"), ("trace.jsonl", "run")])
@pytest.mark.parametrize("resume", [False, True])
def test_out_onto_another_commands_results_names_that_command(signature: str, command: str, resume: bool,
                                                               tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    # it was 'it is not empty', or with --resume 'nothing to resume: no sweep.json'
    sweep = write_sweep(tmp_path, SMALL)
    out = tmp_path / "res"
    out.mkdir()
    (out / signature).write_text('{"kept": true}\n')
    (out / "summary.json").write_text('{"kept": true}\n')
    assert main(["sweep", str(sweep), "--out", str(out), "--no-progress", *(["--resume"] if resume else [])]) == 2
    err = capsys.readouterr().err
    assert f"{out}: the folder holds the results of 'bayesarb {command}', not a sweep" in err, err
    assert sorted(p.name for p in out.iterdir()) == sorted([signature, "summary.json"])
