"""``bayesarb run``: the DESIGN §8 summary, the trace written atomically, the seed said,
the same seed giving the same files, expectations giving exit code 1."""

from __future__ import annotations

import json
import os
from pathlib import Path

import pytest
import yaml

from bayesarb import fileio
from bayesarb.cli import main

ROOT = Path(__file__).resolve().parents[1]
SUMMARY_KEYS = {"scenario", "seed", "outcome", "ticks", "time_s", "path_length_m", "min_clearance_m", "behaviors"}


@pytest.fixture
def short_paper(tmp_path: Path) -> Path:
    """The paper scenario with a 4 s time limit (models by absolute path)."""
    doc = yaml.safe_load((ROOT / "scenarios" / "paper.yaml").read_text())
    doc["time_limit"] = 4
    models = ROOT / "framework" / "bayesarb" / "models"
    doc["controller"]["behavior_network"] = str(models / "paper_bn.yaml")
    doc["controller"]["bayesian_network"] = str(models / "paper_bayes.yaml")
    path = tmp_path / "short.yaml"
    path.write_text(yaml.safe_dump(doc))
    return path


def test_json_summary_has_the_contract_keys_and_says_the_seed(short_paper: Path, capsys) -> None:
    assert main(["run", str(short_paper), "--seed", "7", "--json"]) == 0
    summary = json.loads(capsys.readouterr().out)
    assert SUMMARY_KEYS <= set(summary)
    assert summary["seed"] == 7
    # the goal is out of reach within 4 s: from the start region's nearest corner (0.5, 0.5)
    # the lit area's edge is sqrt(2) * 0.4 - 0.12 = 0.446 m away, 0.4 m at top speed
    assert summary["outcome"] in ("collision", "timeout")
    assert (summary["outcome"] == "timeout") == (summary["ticks"] == 40)
    assert sum(summary["behaviors"].values()) <= summary["ticks"]
    assert summary["time_s"] == pytest.approx(summary["ticks"] * 0.1)
    # the plain output names the seed too, and the default seed is the scenario's
    assert main(["run", str(short_paper)]) == 0
    assert "seed 2005" in capsys.readouterr().out


def test_out_writes_summary_and_one_trace_line_per_tick_reproducibly(short_paper: Path, tmp_path: Path,
                                                                   capsys) -> None:
    a, b = tmp_path / "a", tmp_path / "b"
    for out in (a, b):
        assert main(["run", str(short_paper), "--seed", "3", "--out", str(out)]) == 0
    capsys.readouterr()
    summary = json.loads((a / "summary.json").read_text())
    lines = (a / "trace.jsonl").read_text().splitlines()
    assert len(lines) == summary["ticks"]
    first = json.loads(lines[0])
    assert {"readings", "propositions", "evidence", "posteriors", "record", "selected", "pose"} <= set(first)
    assert (a / "summary.json").read_bytes() == (b / "summary.json").read_bytes()
    assert (a / "trace.jsonl").read_bytes() == (b / "trace.jsonl").read_bytes()
    assert not [p for p in a.iterdir() if p.name.startswith(".")], "no temporary files left"


def test_baseline_arm_has_no_posteriors(short_paper: Path, tmp_path: Path, capsys) -> None:
    assert main(["run", str(short_paper), "--seed", "3", "--arm", "baseline", "--out", str(tmp_path / "o")]) == 0
    capsys.readouterr()
    rows = [json.loads(x) for x in (tmp_path / "o" / "trace.jsonl").read_text().splitlines()]
    assert all(r["posteriors"] is None and not any(r["bias"].values()) for r in rows)


def test_a_failed_expectation_exits_1(short_paper: Path, capsys) -> None:
    doc = yaml.safe_load(short_paper.read_text())
    doc["expect"] = {"seeds": [7], "outcome": "success"}  # 4 s is too short to reach the goal
    short_paper.write_text(yaml.safe_dump(doc))
    assert main(["run", str(short_paper), "--seed", "7"]) == 1
    assert "expectation failed: outcome" in capsys.readouterr().out


def test_unknown_world_is_exit_2_with_a_suggestion(short_paper: Path, capsys) -> None:
    assert main(["run", str(short_paper), "--world", "kinematc"]) == 2
    err = capsys.readouterr().err
    assert "did you mean 'kinematic'" in err and "Traceback" not in err


def test_atomic_write_leaves_no_half_file_when_the_write_fails(tmp_path: Path, monkeypatch) -> None:
    target = tmp_path / "summary.json"
    target.write_text('{"old": true}\n')

    def broken_replace(src, dst):
        raise OSError("disk full")

    monkeypatch.setattr(os, "replace", broken_replace)
    with pytest.raises(OSError):
        fileio.atomic_write_json(target, {"new": True})
    assert target.read_text() == '{"old": true}\n'
    assert [p.name for p in tmp_path.iterdir()] == ["summary.json"]
