"""``bayesarb replay``: what the page's document holds against the traces it was read
from, hand-computed clearances and events, bad input, escaping, and the animation."""

from __future__ import annotations

import json
import math
import re
import shutil
from pathlib import Path

import pytest
from hypothesis import given, strategies as st
from replay_fixtures import HOSTILE, compare_results, read_rows, short_paper

from bayesarb.cli import main
from bayesarb.replay import load_replay
from bayesarb.replay_page import render_page


@pytest.fixture(scope="module")
def results(tmp_path_factory: pytest.TempPathFactory) -> Path:
    return compare_results(tmp_path_factory.mktemp("replay"))


def _page_data(page: str) -> dict:
    m = re.search(r'<script type="application/json" id="replay-data">(.*?)</script>', page, re.S)
    assert m is not None
    return json.loads(m.group(1))


def test_document_holds_each_arms_trace_values_tick_by_tick(results: Path) -> None:
    summary = json.loads((results / "summary.json").read_text())
    seed = summary["trace_seeds"][1]
    doc = load_replay(results, seed=seed)
    assert doc["seed"] == seed and [ep["arm"] for ep in doc["episodes"]] == list(summary["arms"])
    for ep in doc["episodes"]:
        rows = read_rows(results / "traces" / f"{ep['arm']}-{seed}.jsonl")
        assert ep["ticks"] == len(rows)
        for k, row in enumerate(rows):
            assert ep["x"][k] == round(row["pose"][0], 4) and ep["y"][k] == round(row["pose"][1], 4)
            for m, a in row["record"]["activation"].items():
                assert ep["activation"][m][k] == round(a, 4)
                assert ep["executable"][m][k] == int(bool(row["record"]["executable"][m]))
            assert ep["theta"][k] == round(row["record"]["theta"], 4)
            sel = ep["selected"][k]
            assert (None if sel is None else ep["modules"][sel]) == row["selected"]
            assert [ep["proposition_names"][i] for i in ep["propositions"][k]] == row["propositions"]
            assert ep["readings"]["ir"][k] == [round(v, 1) for v in row["readings"]["ir"]]
            for name, pose in row["obstacles"].items():
                assert ep["obstacles"][name]["x"][k] == round(pose[0], 4)
            if ep["arm"] == "proposed":
                for m in ep["modules"]:
                    assert ep["beta"][m][k] == round(row["bias"].get(m, 0.0), 4)
                for e in row["effects"]:
                    states = ep["effects"]["states"][e["node"]]
                    assert ep["effects"]["posterior"][e["node"]][k] == [round(e["posterior"][s], 4) for s in states]
                    assert ep["effects"]["gate"][e["node"]][k] == int(e["gate"])
    base = next(ep for ep in doc["episodes"] if ep["arm"] == "baseline")
    assert base["beta"] is None and "β ≡ 0" in base["notes"]["beta"] and base["effects"] is None
    # the IR rays come from the sensor's declared directions
    from bayesarb_khepera.sensors import IR_RANGE, SENSOR_ANGLES_DEG

    assert doc["sensors"]["ir"]["directions_deg"] == list(SENSOR_ANGLES_DEG)
    assert doc["sensors"]["ir"]["range_m"] == IR_RANGE
    assert doc["robot_radius"] == summary["robot"]["diameter"] / 2


def _hand_folder(tmp_path: Path, rows: list[dict], arm: str = "proposed", seed: int = 7,
                 summary: dict | None = None) -> Path:
    folder = tmp_path / "hand"
    (folder / "traces").mkdir(parents=True)
    (folder / "traces" / f"{arm}-{seed}.jsonl").write_text("".join(json.dumps(r) + "\n" for r in rows))
    doc = {"scenario": "hand", "arms": {arm: {}}, "trace_seeds": [seed],
           "arena": {"width": 1.0, "height": 1.0, "walls": []}, "goal": {"x": 0.9, "y": 0.9, "radius": 0.1},
           "robot": {"diameter": 0.07},
           "layouts": {str(seed): {"cylinders": [{"x": 0.6, "y": 0.5, "radius": 0.03}], "robot": [0.5, 0.5, 0],
                                   "moving": [{"name": "obstacle0", "diameter": 0.07}]}}}
    (folder / "summary.json").write_text(json.dumps(summary if summary is not None else doc))
    return folder


def test_clearance_and_events_by_hand(tmp_path: Path) -> None:
    # tick 0: a cylinder 0.1 m from the robot's centre (radius 0.03), the robot's radius
    # 0.035: clearance 0.035 to the cylinder; the obstacle robot at 0.3 m, the walls 0.5 m.
    # tick 1: the robot at (0.5, 0.05): the south wall is 0.05 - 0.035 = 0.015 away.
    # tick 2: a turn starts while near_obstacle holds (an avoidance); tick 3 hits the cylinder.
    rows = [
        {"tick": 0, "time": 0.1, "pose": [0.5, 0.5, 0.0], "obstacles": {"obstacle0": [0.2, 0.5, 0.0]},
         "propositions": ["nothing"], "selected": "go_straight", "running": "go_straight", "events": []},
        {"tick": 1, "time": 0.2, "pose": [0.5, 0.05, 0.0], "obstacles": {"obstacle0": [0.2, 0.5, 0.0]},
         "propositions": ["nothing"], "selected": None, "running": "go_straight", "events": []},
        {"tick": 2, "time": 0.3, "pose": [0.5, 0.5, 0.0], "obstacles": {"obstacle0": [0.2, 0.5, 0.0]},
         "propositions": ["near_obstacle"], "selected": "turn_left", "running": "turn_left", "events": []},
        {"tick": 3, "time": 0.4, "pose": [0.535, 0.5, 0.0], "obstacles": {"obstacle0": [0.2, 0.5, 0.0]},
         "propositions": ["near_obstacle"], "selected": None, "running": "turn_left",
         "events": [{"kind": "collision", "body": "robot", "other": "cylinder:cylinder0"}]},
    ]
    doc = load_replay(_hand_folder(tmp_path, rows))
    ep = doc["episodes"][0]
    assert ep["clearance"][0] == pytest.approx(0.1 - 0.03 - 0.035, abs=1e-4)
    assert ep["nearest"][0] == "cylinder"
    assert ep["clearance"][1] == pytest.approx(0.05 - 0.035, abs=1e-4) and ep["nearest"][1] == "wall"
    assert ep["clearance"][3] == pytest.approx(0.065 - 0.03 - 0.035, abs=1e-4)
    assert [(e["index"], e["kind"]) for e in ep["events"]] == [(2, "avoidance"), (3, "collision")]
    assert ep["events"][1]["text"] == "collision with cylinder:cylinder0"
    assert ep["outcome"].startswith("collision with cylinder:cylinder0")
    assert ep["heading_deg"] == [0.0, 0.0, 0.0, 0.0]
    # nothing about the behavior network in this trace: those panels carry notes
    assert "activation" not in ep and ep["modules"] == ["go_straight", "turn_left"]
    assert "no behavior-network records" in ep["notes"]["activation"]
    assert "effects" in ep["notes"] and "readings" in ep["notes"]
    page = render_page(doc)
    assert _page_data(page) == json.loads(json.dumps(doc))


def test_n_named_arms_are_found_from_the_trace_files(results: Path, tmp_path: Path) -> None:
    copy = tmp_path / "res"
    shutil.copytree(results, copy)
    summary = json.loads((copy / "summary.json").read_text())
    seed = summary["trace_seeds"][0]
    shutil.copy(copy / "traces" / f"proposed-{seed}.jsonl", copy / "traces" / f"go-ahead-off-{seed}.jsonl")
    doc = load_replay(copy, seed=seed)
    assert [ep["arm"] for ep in doc["episodes"]] == ["baseline", "proposed", "go-ahead-off"]
    doc = load_replay(copy, seed=seed, arms=["go-ahead-off", "baseline"])
    assert [ep["arm"] for ep in doc["episodes"]] == ["go-ahead-off", "baseline"]


def test_run_folder_and_single_trace_file(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    scenario = short_paper(tmp_path, name="short", time_limit=3)
    out = tmp_path / "run"
    assert main(["run", str(scenario), "--seed", "5", "--arm", "baseline", "--out", str(out)]) == 0
    doc = load_replay(out)
    assert doc["seed"] == 5 and [ep["arm"] for ep in doc["episodes"]] == ["baseline"]
    assert doc["scene"] is not None and len(doc["scene"]["cylinders"]) == 4
    doc2 = load_replay(out / "trace.jsonl")
    assert doc2["episodes"][0]["x"] == doc["episodes"][0]["x"] and doc2["seed"] == 5
    # a lone trace file, nothing beside it: drawn without the arena, and said so
    lone = tmp_path / "lone" / "proposed-12.jsonl"
    lone.parent.mkdir()
    shutil.copy(out / "trace.jsonl", lone)
    doc3 = load_replay(lone)
    assert doc3["seed"] == 12 and doc3["scene"] is None and "not drawn" in doc3["scene_note"]
    assert doc3["episodes"][0]["clearance"] is None
    page = tmp_path / "p.html"
    assert main(["replay", str(lone), "--out", str(page)]) == 0
    assert "wrote" in capsys.readouterr().out and page.stat().st_size > 10_000


def _fails(capsys: pytest.CaptureFixture[str], *argv: str) -> str:
    assert main(["replay", *argv]) == 2
    err = capsys.readouterr().err
    assert "Traceback" not in err
    return err


def test_bad_input_says_what_is_missing_and_what_is_there(results: Path, tmp_path: Path,
                                                          capsys: pytest.CaptureFixture[str]) -> None:
    summary = json.loads((results / "summary.json").read_text())
    seeds = summary["trace_seeds"]
    page = str(tmp_path / "p.html")
    bare = tmp_path / "bare"
    bare.mkdir()
    shutil.copy(results / "summary.json", bare / "summary.json")
    shutil.copy(results / "trials.jsonl", bare / "trials.jsonl")
    err = _fails(capsys, str(bare), "--out", page)
    assert "holds no traces" in err and "summary.json" in err and "trials.jsonl" in err
    err = _fails(capsys, str(results), "--seed", "999", "--out", page)
    assert "no trace of seed 999" in err and all(str(s) in err for s in seeds) and "--seed" in err
    err = _fails(capsys, str(results), "--arms", "baseline,nope", "--out", page)
    assert "'nope'" in err and "baseline (seeds" in err and "proposed (seeds" in err
    err = _fails(capsys, str(tmp_path / "absent"), "--out", page)
    assert "not found" in err
    err = _fails(capsys, str(results))
    assert "--out" in err and "--gif" in err
    err = _fails(capsys, str(results), "--gif", str(tmp_path / "a.avi"))
    assert ".gif or an .mp4" in err
    # a truncated last line: the file and the line, and how much is readable
    copy = tmp_path / "cut"
    shutil.copytree(results, copy)
    trace = copy / "traces" / f"proposed-{seeds[0]}.jsonl"
    text = trace.read_text()
    n = text.count("\n")
    trace.write_text(text[: len(text) - 40])
    err = _fails(capsys, str(copy), "--seed", str(seeds[0]), "--out", page)
    assert str(trace) in err and f"line {n}" in err and "truncated" in err and f"lines 1-{n - 1}" in err
    assert not Path(page).exists()
    # a row whose field has the wrong type: the line and the key path inside it
    rows = text.splitlines()
    bad = json.loads(rows[2])
    bad["record"]["activation"]["go_straight"] = "high"
    trace.write_text("\n".join(rows[:2] + [json.dumps(bad)] + rows[3:]) + "\n")
    err = _fails(capsys, str(copy), "--seed", str(seeds[0]), "--out", page)
    assert "line 3: record.activation.go_straight" in err and "valid number" in err
    # a seed held by one arm only, asked for both
    (copy / "traces" / f"baseline-{seeds[1]}.jsonl").unlink()
    err = _fails(capsys, str(copy), "--seed", str(seeds[1]), "--arms", "baseline,proposed", "--out", page)
    assert "'baseline' has no trace of seed" in err


def test_the_hostile_scenario_name_is_text_in_the_page(results: Path, tmp_path: Path) -> None:
    page = tmp_path / "p.html"
    assert main(["replay", str(results), "--out", str(page)]) == 0
    html = page.read_text()
    assert HOSTILE not in html and "alert(1)" in html  # the name is there, never as markup
    assert "<title>&lt;script&gt;alert(1)&lt;/script&gt;" in html
    assert html.count("<script") == 2  # the data element and the page's own script
    assert _page_data(html)["scenario"] == HOSTILE


@given(st.text(max_size=40))
def test_any_name_survives_embedding_and_cannot_close_the_data_element(name: str) -> None:
    doc = {"scenario": name, "seed": 1, "episodes": [{"arm": name, "modules": [name, "x" + name]}]}
    page = render_page(doc)
    data = re.search(r'id="replay-data">(.*?)</script>', page, re.S).group(1)
    assert "<" not in data and ">" not in data and "&" not in data
    assert json.loads(data) == doc


def test_gif_frames(results: Path, tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    from PIL import Image

    gif = tmp_path / "a.gif"
    assert main(["replay", str(results), "--gif", str(gif), "--every", "20"]) == 0
    out = capsys.readouterr().out
    frames = int(re.search(r"\((\d+) frames\)", out).group(1))
    ticks = max(ep["ticks"] for ep in load_replay(results)["episodes"])
    assert frames == math.ceil(ticks / 20) + (0 if (ticks - 1) % 20 == 0 else 1)
    with Image.open(gif) as im:
        assert im.format == "GIF" and im.n_frames == frames


def test_no_browser_skips_with_the_reason_but_fails_under_ci(monkeypatch: pytest.MonkeyPatch) -> None:
    from browser import require_browser

    monkeypatch.setenv("BAYESARB_CHROMIUM", "/nonexistent/chromium")
    # named too, so the test does not depend on a chromedriver on PATH
    monkeypatch.setenv("BAYESARB_CHROMEDRIVER", "/nonexistent/chromedriver")
    monkeypatch.delenv("CI", raising=False)
    with pytest.raises(pytest.skip.Exception, match="/nonexistent/chromium is not an executable"):
        require_browser()
    monkeypatch.setenv("CI", "true")
    with pytest.raises(pytest.fail.Exception, match="CI is set but the browser test cannot run"):
        require_browser()


def test_a_lone_trace_that_names_no_seed(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    trace = tmp_path / "trace.jsonl"
    trace.write_text("".join(json.dumps({"time": 0.1 * k, "pose": [0.1 * k, 0.0, 0.0]}) + "\n" for k in range(5)))
    page = tmp_path / "p.html"
    assert main(["replay", str(trace), "--out", str(page)]) == 0
    assert "seed unknown" in capsys.readouterr().out
    doc = _page_data(page.read_text())
    assert doc["seed"] is None and doc["episodes"][0]["arm"] == "trace"
    assert "<title>trace: bayesarb replay</title>" in page.read_text()


def test_mp4_needs_ffmpeg(results: Path, tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    from matplotlib import animation

    mp4 = tmp_path / "a.mp4"
    if animation.writers.is_available("ffmpeg"):
        assert main(["replay", str(results), "--gif", str(mp4), "--every", "30"]) == 0
        assert mp4.read_bytes()[4:8] == b"ftyp"
    else:
        err = _fails(capsys, str(results), "--gif", str(mp4))
        assert "needs ffmpeg" in err and not mp4.exists()
