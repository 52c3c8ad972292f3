"""``bayesarb plot`` on synthetic compare results."""

from __future__ import annotations

import json
import shutil
from pathlib import Path

import pytest
from test_experiment_fakes import fake_factory, write_fake_scenario

from bayesarb import experiment
from bayesarb.cli import main
from bayesarb.kit import RobotTerms
from bayesarb.plotting import avoidance_events, behavior_series, load_results
from bayesarb.plugins import get_host

PNG = b"\x89PNG\r\n\x1a\n"


@pytest.fixture(scope="module")
def results(tmp_path_factory: pytest.TempPathFactory) -> Path:
    root = tmp_path_factory.mktemp("plot")
    path = write_fake_scenario(root / "sc")
    mp = pytest.MonkeyPatch()
    mp.setattr(experiment, "_default_factory", fake_factory)
    try:
        assert main(["compare", str(path), "--trials", "8", "--jobs", "1", "--no-progress", "--json",
                     "--out", str(root / "res")]) == 0
    finally:
        mp.undo()
    return root / "res"


def _pngs(folder: Path) -> dict[str, bytes]:
    return {p.name: p.read_bytes() for p in folder.glob("*.png")}


def test_writes_the_figures(results: Path, tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    out = tmp_path / "figs"
    assert main(["plot", str(results), "--out", str(out), "--same-direction", str(results), str(results)]) == 0
    pngs = _pngs(out)
    assert set(pngs) == {"fig2_success.png", "fig3_behaviors_angles.png", "fig4_trajectory.png",
                         "fig5_same_direction.png"}
    assert all(b.startswith(PNG) and len(b) > 5000 for b in pngs.values())
    text = capsys.readouterr().out
    assert text.count("wrote ") == 4


def test_without_same_direction_fig5_is_skipped_with_a_note(results: Path, tmp_path: Path,
                                                            capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["plot", str(results), "--out", str(tmp_path)]) == 0
    assert "fig5_same_direction.png" not in _pngs(tmp_path)
    assert "--same-direction" in capsys.readouterr().err


def test_layout_rebuilt_from_the_scenario_file(results: Path, tmp_path: Path) -> None:
    # an older summary without layouts: the scene comes from the scenario file and the seed
    copy = tmp_path / "res"
    shutil.copytree(results, copy)
    summary = json.loads((copy / "summary.json").read_text())
    seed = summary["trace_seeds"][0]
    recorded = load_results(copy).scene(seed)
    del summary["layouts"]
    (copy / "summary.json").write_text(json.dumps(summary))
    rebuilt = load_results(copy).scene(seed)
    assert [v for c in rebuilt.cylinders for v in c] == pytest.approx([v for c in recorded.cylinders for v in c])
    assert rebuilt.walls == recorded.walls and rebuilt.goal == recorded.goal
    assert main(["plot", str(copy)]) == 0
    assert "fig4_trajectory.png" in _pngs(copy)


def test_series_and_avoidances_from_rows(results: Path) -> None:
    res = load_results(results)
    seed = res.summary["trace_seeds"][0]
    rows = res.traces[("proposed", seed)]
    t, y, table = behavior_series(rows)
    assert len(t) == len(rows) and table["turn_left"] == 2 and table["go_straight"] == 1
    # the fake turns left at tick 15 with near_obstacle: one avoidance there, as the summary counts it
    ev = avoidance_events(rows, res.scene(seed))
    assert [e["tick"] for e in ev] == [15] and ev[0]["behavior"] == "turn_left"
    lines = [json.loads(x) for x in (results / "trials.jsonl").read_text().splitlines()]
    (line,) = [x for x in lines if x["arm"] == "proposed" and x["seed"] == seed]
    assert len(ev) == line["summary"]["avoidances"]
    assert ev[0]["nearest"] in {"moving", "cylinder", "wall"}


def test_an_unknown_module_gets_its_own_code() -> None:
    rows = [{"time": 0.1, "pose": [0, 0, 0], "running": None}, {"time": 0.2, "pose": [0, 0, 0], "running": "dance"},
            {"time": 0.3, "pose": [0, 0, 0], "running": "go_straight"}]
    # the Khepera kit declares the paper's order: go_straight 1 ... follow_light 4
    codes = RobotTerms.from_metadata(get_host().get("perception", "khepera").metadata).behavior_codes()
    assert codes == {"go_straight": 1, "turn_left": 2, "turn_right": 3, "follow_light": 4}
    _, y, table = behavior_series(rows, codes)
    assert table["dance"] == 5 and y[1] == 5 and y[2] == 1 and y[0] != y[0]  # NaN before any selection
    # a kit that declares no order: codes in order of first appearance
    _, y, table = behavior_series(rows)
    assert table == {"dance": 1, "go_straight": 2} and y[1] == 1 and y[2] == 2


@pytest.mark.parametrize("setup, needle", [
    (lambda d: None, "results folder not found"),
    (lambda d: d.mkdir(), "holds no summary.json"),
    (lambda d: (d.mkdir(), (d / "summary.json").write_text("{oops")), "invalid JSON"),
    (lambda d: (d.mkdir(), (d / "summary.json").write_text('{"scenario": "x"}')), "arms"),
    (lambda d: (d.mkdir(), (d / "summary.json").write_text('{"arms": {"baseline": {"ci95": [0, 1]}}}')),
     "arms.baseline.success_rate: missing"),
])
def test_bad_folder_exit_2(tmp_path: Path, capsys: pytest.CaptureFixture[str], setup, needle: str) -> None:
    folder = tmp_path / "bad"
    setup(folder)
    assert main(["plot", str(folder)]) == 2
    err = capsys.readouterr().err
    assert needle in err and "Traceback" not in err


@pytest.mark.parametrize("change, key, needle", [
    # plot read traces with a looser check of its own than replay's: each was an internal error
    # (could not convert string to float, list index out of range, unhashable type) ...
    ({"pose": "abc"}, "pose", "valid list"),
    ({"pose": [0.1]}, "pose", "pose must be [x, y, heading], got [0.1]"),
    ({"time": "late"}, "time", "valid number"),
    ({"running": ["go_straight"]}, "running", "valid string"),
    ({"obstacles": {"obstacle": [0.5]}}, "obstacles.obstacle", "must be [x, y, ...], got [0.5]"),
    # ... or a figure drawn from nonsense
    # a list index reads as one in every key path ([0]; it was pose.0 here alone)
    ({"pose": [None, 0.1, 0.0]}, "pose[0]", "valid number"),
    ({"time": float("nan")}, "time", "must be finite, got nan"),
    ({"propositions": 5}, "propositions", "valid list"),
])
@pytest.mark.parametrize("command", ["plot", "replay"])
def test_a_trace_row_of_the_wrong_shape_is_refused_by_plot_and_replay_alike(
        command: str, change: dict, key: str, needle: str, results: Path, tmp_path: Path,
        capsys: pytest.CaptureFixture[str]) -> None:
    copy = tmp_path / "res"
    shutil.copytree(results, copy)
    for victim in (copy / "traces").glob("*.jsonl"):  # whichever trial the command picks
        lines = victim.read_text().splitlines()
        row = json.loads(lines[1])
        row.update(change)
        lines[1] = json.dumps(row)
        victim.write_text("\n".join(lines) + "\n")
    out = ["--out", str(tmp_path / ("figs" if command == "plot" else "page.html"))]
    assert main([command, str(copy), *out]) == 2
    err = capsys.readouterr().err
    assert f".jsonl: line 2: {key}: " in err and needle in err and "internal error" not in err, err
    assert not list(tmp_path.glob("figs/*.png")) and not (tmp_path / "page.html").exists()


def _first_layout(d: dict) -> dict:
    return d["layouts"][next(iter(d["layouts"]))]


@pytest.mark.parametrize("change, key, needle", [
    # the parts of summary.json that draw a trial: each was an internal error in plot and replay
    (lambda d: _first_layout(d).update(cylinders=[{"x": "a"}]), "layouts.*.cylinders[0].x", "valid number"),
    (lambda d: d.update(layouts=[1, 2]), "layouts", "valid dictionary"),
    (lambda d: d.update(arena="big"), "arena", "valid dictionary"),
    (lambda d: d["arena"].update(walls=[[1, 2, 3]]), "arena.walls[0]", "at most 2 items"),
    (lambda d: d["goal"].pop("radius"), "goal.radius", "Field required"),
    (lambda d: d["goal"].update(radius=float("nan")), "goal.radius", "finite number"),
    (lambda d: _first_layout(d).update(moving=[{"diameter": "big"}]), "layouts.*.moving[0].diameter",
     "valid number"),
    (lambda d: d.update(trace_seeds="abc"), "trace_seeds", "valid list"),
    (lambda d: d.update(robot="khepera"), "robot", "valid dictionary"),
    (lambda d: (d.pop("layouts"), d.update(scenario_file=5)), "scenario_file", "valid string"),
])
@pytest.mark.parametrize("command", ["plot", "replay"])
def test_a_summary_whose_drawing_parts_are_damaged_is_refused(command: str, change, key: str, needle: str,
                                                              results: Path, tmp_path: Path,
                                                              capsys: pytest.CaptureFixture[str]) -> None:
    copy = tmp_path / "res"
    shutil.copytree(results, copy)
    summary = json.loads((copy / "summary.json").read_text())
    key = key.replace("*", next(iter(summary["layouts"])))
    change(summary)
    (copy / "summary.json").write_text(json.dumps(summary))
    out = ["--out", str(tmp_path / ("figs" if command == "plot" else "page.html"))]
    assert main([command, str(copy), *out]) == 2
    err = capsys.readouterr().err
    assert f"{copy / 'summary.json'}: {key}: " in err and needle in err and "internal error" not in err, err
    assert not list(tmp_path.glob("figs/*.png")) and not (tmp_path / "page.html").exists()


def test_plot_names_the_summary_whose_scenario_file_cannot_rebuild_a_layout(
        results: Path, tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    # the message named the missing file alone, not where it came from
    copy = tmp_path / "res"
    shutil.copytree(results, copy)
    summary = json.loads((copy / "summary.json").read_text())
    summary.pop("layouts")
    summary["scenario_file"] = str(tmp_path / "gone.yaml")
    (copy / "summary.json").write_text(json.dumps(summary))
    assert main(["plot", str(copy), "--out", str(tmp_path / "figs")]) == 2
    err = capsys.readouterr().err
    assert f"{copy / 'summary.json'}: scenario_file: no layouts" in err and f"{tmp_path / 'gone.yaml'}: file not found" in err


def test_bad_trace_line_exit_2(results: Path, tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    copy = tmp_path / "res"
    shutil.copytree(results, copy)
    victim = sorted((copy / "traces").glob("*.jsonl"))[0]
    victim.write_text(victim.read_text() + '{"tick": 1}\n')
    assert main(["plot", str(copy)]) == 2
    assert "not a trace row" in capsys.readouterr().err


def test_plot_on_a_run_folder_says_it_is_one_run_and_names_replay(tmp_path: Path,
                                                                 capsys: pytest.CaptureFixture[str]) -> None:
    # it said only "no 'arms': not a comparison summary"
    run_dir = tmp_path / "run"
    assert main(["run", str(Path(__file__).resolve().parents[1] / "scenarios" / "paper.yaml"), "--seed", "3",
                 "--out", str(run_dir)]) == 0
    capsys.readouterr()
    assert main(["plot", str(run_dir), "--out", str(tmp_path / "figs")]) == 2
    err = capsys.readouterr().err
    assert f"{run_dir / 'summary.json'}: arms: no 'arms': not a comparison summary; it is one run's (bayesarb run)" in err
    assert f"'bayesarb replay {run_dir}' shows the run" in err
    assert not (tmp_path / "figs").exists()
    assert main(["replay", str(run_dir), "--out", str(tmp_path / "r.html")]) == 0  # what the message offers works
