"""``bayesarb compare`` through the command line, on synthetic episodes."""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

import pytest
from test_experiment_fakes import SUCCESS_P, FakeController, fake_factory, write_fake_scenario

from bayesarb import experiment
from bayesarb.cli import main
from bayesarb.experiment import trial_seeds, wilson_interval

ARM_KEYS = {"success_rate", "ci95", "collision_rate", "timeout_rate", "mean_time_to_goal_s"}


@pytest.fixture()
def fake(monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setattr(experiment, "_default_factory", fake_factory)


def _compare(capsys: pytest.CaptureFixture[str], *argv: str) -> tuple[int, str, str]:
    code = main(["compare", *argv, "--no-progress"])
    out, err = capsys.readouterr()
    return code, out, err


def test_json_schema(fake: None, tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    path = write_fake_scenario(tmp_path)
    code, out, _ = _compare(capsys, str(path), "--trials", "20", "--jobs", "1", "--json")
    assert code == 0
    doc = json.loads(out)
    assert set(doc) == {"scenario", "trials", "seed", "arms", "fisher_p", "reference", "pairwise"}
    # two arms: the one pairwise test is the paper's, and Holm over one test changes nothing
    assert doc["reference"] == "baseline" and [r["arm"] for r in doc["pairwise"]] == ["proposed"]
    assert doc["pairwise"][0]["fisher_p"] == doc["pairwise"][0]["p_holm"] == doc["fisher_p"]
    assert doc["scenario"] == "fake-pen" and doc["trials"] == 20 and doc["seed"] == 11  # the scenario's seed
    assert set(doc["arms"]) == {"baseline", "proposed"}
    for arm in doc["arms"].values():
        assert ARM_KEYS <= set(arm)
        assert len(arm["ci95"]) == 2 and arm["ci95"][0] <= arm["success_rate"] <= arm["ci95"][1]
        assert arm["success_rate"] + arm["collision_rate"] + arm["timeout_rate"] == pytest.approx(1.0)
    # recount independently from the fake's own episodes
    seeds = trial_seeds(11, 20)
    from bayesarb.scenario import load_scenario

    sc = load_scenario(path)
    for arm in ("baseline", "proposed"):
        c = FakeController(sc, arm)
        k = sum(c.run(s).summary["outcome"] == "success" for s in seeds)
        assert doc["arms"][arm]["success_rate"] == pytest.approx(k / 20)
        assert doc["arms"][arm]["ci95"] == pytest.approx(list(wilson_interval(k, 20)), abs=1e-6)
    assert 0.0 <= doc["fisher_p"] <= 1.0
    assert SUCCESS_P["baseline"] < SUCCESS_P["proposed"]


def test_same_numbers_for_any_jobs(fake: None, tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    path = write_fake_scenario(tmp_path)
    outs = []
    for jobs in ("1", "2"):
        code, out, _ = _compare(capsys, str(path), "--trials", "15", "--seed", "4", "--jobs", jobs, "--json",
                                "--out", str(tmp_path / f"r{jobs}"))
        assert code == 0
        outs.append(out)
    assert outs[0] == outs[1]
    assert (tmp_path / "r1" / "trials.jsonl").read_text() == (tmp_path / "r2" / "trials.jsonl").read_text()


def test_out_folder(fake: None, tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    path = write_fake_scenario(tmp_path)
    out = tmp_path / "results"
    code, text, _ = _compare(capsys, str(path), "--trials", "6", "--seed", "9", "--jobs", "2", "--out", str(out))
    assert code == 0
    assert "seed 9" in text and "Fisher" in text and "wall time" in text and "6 trials per arm" in text
    summary = json.loads((out / "summary.json").read_text())
    assert summary["seed"] == 9 and summary["trial_seeds"] == trial_seeds(9, 6)
    assert Path(summary["scenario_file"]) == path.resolve()
    lines = [json.loads(x) for x in (out / "trials.jsonl").read_text().splitlines()]
    assert [(r["arm"], r["seed"]) for r in lines] == [(a, s) for a in ("baseline", "proposed") for s in trial_seeds(9, 6)]
    assert all(r["summary"]["seed"] == r["seed"] for r in lines)
    assert not (out / "trials.partial.jsonl").exists()
    traced = trial_seeds(9, 3)
    assert summary["trace_seeds"] == traced
    for arm in ("baseline", "proposed"):
        for s in traced:
            rows = (out / "traces" / f"{arm}-{s}.jsonl").read_text().splitlines()
            first = json.loads(rows[0])
            assert "pose" in first and "record" in first
    assert sorted(summary["layouts"]) == sorted(str(s) for s in traced)
    assert len(summary["layouts"][str(traced[0])]["cylinders"]) == 4  # 2 fixed + 2 random


class _Crashing(FakeController):
    def run(self, seed: int, trace: bool = False, on_tick: Any = None, truth: bool = False) -> Any:
        if self.arm == "proposed" and seed == trial_seeds(1, 4)[2]:
            raise RuntimeError("wheel fell off")
        return super().run(seed, trace, on_tick, truth)


def test_a_crash_names_the_trial_and_keeps_finished_ones(monkeypatch: pytest.MonkeyPatch, tmp_path: Path,
                                                         capsys: pytest.CaptureFixture[str]) -> None:
    monkeypatch.setattr(experiment, "_default_factory", lambda sc, arm: _Crashing(sc, arm))
    path = write_fake_scenario(tmp_path)
    out = tmp_path / "results"
    code, _, err = _compare(capsys, str(path), "--trials", "4", "--seed", "1", "--jobs", "1", "--out", str(out))
    bad = trial_seeds(1, 4)[2]
    assert code == 1
    assert f"arm proposed, seed {bad}" in err and "wheel fell off" in err and "trials.partial.jsonl" in err
    kept = [json.loads(x) for x in (out / "trials.partial.jsonl").read_text().splitlines()]
    assert len(kept) == 5  # trials 0..1 of both arms and trial 2 of the baseline ran before the crash
    assert not (out / "summary.json").exists() and not (out / "trials.jsonl").exists()


@pytest.mark.parametrize("argv, needle", [
    (["--trials", "0"], "--trials must be at least 1"),
    (["--jobs", "0"], "--jobs must be at least 1"),
    (["--seed", "-3"], "non-negative"),
])
def test_bad_options_exit_2(fake: None, tmp_path: Path, capsys: pytest.CaptureFixture[str], argv: list[str],
                            needle: str) -> None:
    path = write_fake_scenario(tmp_path)
    code, _, err = _compare(capsys, str(path), *argv)
    assert code == 2 and needle in err


def test_missing_scenario_exit_2(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    code, _, err = _compare(capsys, str(tmp_path / "nope.yaml"))
    assert code == 2 and "nope.yaml" in err and "not found" in err


def test_out_is_a_file_exit_2(fake: None, tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    path = write_fake_scenario(tmp_path)
    (tmp_path / "taken").write_text("x")
    code, _, err = _compare(capsys, str(path), "--trials", "2", "--out", str(tmp_path / "taken"))
    assert code == 2 and "must be a directory" in err
