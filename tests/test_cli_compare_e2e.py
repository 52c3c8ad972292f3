"""``compare``, ``plot`` and ``explain`` end to end on a shortened paper scenario (real
world, perception, behavior network and exact engine)."""

from __future__ import annotations

import json
from pathlib import Path

import pytest
import yaml

from bayesarb.resources import resolve_model_path

from bayesarb.cli import main

REPO = Path(__file__).resolve().parent.parent
PAPER = REPO / "scenarios" / "paper.yaml"


@pytest.fixture(scope="module")
def short_paper(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """The paper scenario cut to 4 s (the model paths made absolute)."""
    if not PAPER.is_file():
        pytest.skip("scenarios/paper.yaml not there yet")
    from bayesarb.errors import UnknownNameError
    from bayesarb.experiment import make_controller
    from bayesarb.scenario import load_scenario

    try:
        make_controller(load_scenario(PAPER), "proposed").close()
    except (UnknownNameError, ImportError) as exc:  # a built-in plugin not there yet
        pytest.skip(f"the paper scenario cannot run yet: {exc}")
    doc = yaml.safe_load(PAPER.read_text())
    doc["time_limit"] = 4.0
    for key in ("behavior_network", "bayesian_network"):
        doc["controller"][key] = str(resolve_model_path(doc["controller"][key], PAPER.parent).resolve())
    path = tmp_path_factory.mktemp("short") / "short_paper.yaml"
    path.write_text(yaml.safe_dump(doc))
    return path


def test_same_numbers_for_any_jobs_and_plots(short_paper: Path, tmp_path: Path,
                                             capsys: pytest.CaptureFixture[str]) -> None:
    outs = []
    for jobs in ("1", "2"):
        code = main(["compare", str(short_paper), "--trials", "5", "--jobs", jobs, "--no-progress", "--json",
                     "--out", str(tmp_path / jobs)])
        out, err = capsys.readouterr()
        assert code == 0, err
        outs.append(out)
    assert outs[0] == outs[1]
    assert (tmp_path / "1" / "trials.jsonl").read_text() == (tmp_path / "2" / "trials.jsonl").read_text()
    doc = json.loads(outs[0])
    assert doc["trials"] == 5 and set(doc["arms"]) == {"baseline", "proposed"}
    # every trial of the summary is a real episode of at most the time limit
    lines = [json.loads(x) for x in (tmp_path / "1" / "trials.jsonl").read_text().splitlines()]
    assert len(lines) == 10 and all(r["summary"]["time_s"] <= 4.0 + 1e-9 for r in lines)
    assert main(["plot", str(tmp_path / "1"), "--same-direction", str(tmp_path / "2")]) == 0
    capsys.readouterr()
    assert {p.name for p in (tmp_path / "1").glob("*.png")} == {
        "fig2_success.png", "fig3_behaviors_angles.png", "fig4_trajectory.png", "fig5_same_direction.png"}


def test_explain_on_the_real_loop(short_paper: Path, capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["explain", str(short_paper), "--tick", "3", "--json"]) == 0
    doc = json.loads(capsys.readouterr().out)
    assert doc["tick"] == 3 and len(doc["modules"]) == 4
    assert {m["name"] for m in doc["modules"]} == {"go_straight", "turn_left", "turn_right", "follow_light"}
    for m in doc["modules"]:
        assert m["reaches_theta"] == (m["executable"] and m["activation"] >= doc["theta"])
    winners = [m["name"] for m in doc["modules"] if m["winner"]]
    assert winners == ([doc["selected"]] if doc["selected"] else [])
    assert main(["explain", str(short_paper), "--tick", "100000"]) == 2
    assert "beyond the episode's end" in capsys.readouterr().err
