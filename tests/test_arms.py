"""Arms: the ``bayesarb_register_arms`` hook, scenario ``arms:`` blocks, the reference
arms, N-arm statistics (Holm against its step-down definition) and bad input."""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

import numpy as np
import pytest
import yaml
from hypothesis import given
from hypothesis import strategies as st
from test_experiment_fakes import FakeController, write_fake_scenario

import bayesarb
from bayesarb import experiment
from bayesarb.arms import arm_names, build_arm, check_arms
from bayesarb.behaviornet import load_behavior_network
from bayesarb.cli import main
from bayesarb.errors import InputError
from bayesarb.expect import plan_batches, trial_failures
from bayesarb.experiment import compare_statistics, fisher_exact_p, holm_adjust, run_trials, trial_seeds
from bayesarb.plugins import PluginHost, get_host, reset_host
from bayesarb.scenario import load_scenario
from bayesarb_khepera.behaviors import Reactive

ROOT = Path(__file__).resolve().parents[1]
MODELS = ROOT / "scenarios" / "models"
FIVE = ["baseline", "proposed", "baseline-tiebreak", "reactive", "oracle-bias"]


def _short(tmp_path: Path, name: str = "paper", time_limit: float = 4, **extra: Any) -> Path:
    doc = yaml.safe_load((ROOT / "scenarios" / f"{name}.yaml").read_text())
    doc["time_limit"] = time_limit
    doc["controller"]["behavior_network"] = str(MODELS / "paper_bn.yaml")
    doc["controller"]["bayesian_network"] = str(MODELS / "paper_bayes.yaml")
    doc.pop("expect", None)
    doc.update(extra)
    path = tmp_path / f"{name}-short.yaml"
    path.write_text(yaml.safe_dump(doc, sort_keys=False))
    return path


# -- the hook -------------------------------------------------------------------------


class MyArmPlugin:
    @bayesarb.hookimpl
    def bayesarb_register_arms(self, register: Any) -> None:
        register("mine", lambda scenario, host: FakeController(scenario, "proposed"), description="a fake")


@pytest.fixture
def host_with_mine():
    host = PluginHost()  # every installed plugin, plus a throwaway one
    host.register_plugin(MyArmPlugin(), "my-arms")
    assert host.problems == []
    reset_host(host)
    yield host
    reset_host(None)


def test_built_in_arms_are_ordinary_registered_items() -> None:
    items = {i.name: i for i in get_host().all_items() if i.kind == "arm"}
    assert set(FIVE) <= set(items)
    assert items["baseline"].plugin == items["proposed"].plugin == "arms"
    assert items["reactive"].plugin == "khepera"
    assert all(items[a].metadata.get("description") for a in FIVE)


def test_a_plugin_arm_runs_in_compare_beside_the_paper_arms(host_with_mine: PluginHost, tmp_path: Path,
                                                             capsys: pytest.CaptureFixture[str],
                                                             monkeypatch: pytest.MonkeyPatch) -> None:
    path = write_fake_scenario(tmp_path)
    # baseline and proposed from the fakes too: only the registry decides what "mine" is
    real_build = experiment._default_factory
    monkeypatch.setattr(experiment, "_default_factory",
                        lambda s, arm: real_build(s, arm) if arm == "mine" else FakeController(s, arm))
    assert main(["compare", str(path), "--arms", "baseline,proposed,mine", "--trials", "12", "--jobs", "1",
                 "--no-progress", "--json"]) == 0
    doc = json.loads(capsys.readouterr().out)
    assert list(doc["arms"]) == ["baseline", "proposed", "mine"]
    # "mine" is the fake proposed under another name: the same outcomes on the same seeds
    assert doc["arms"]["mine"]["successes"] == doc["arms"]["proposed"]["successes"]
    assert [r["arm"] for r in doc["pairwise"]] == ["proposed", "mine"]


# -- bad input --------------------------------------------------------------------------


@pytest.mark.parametrize("argv, needle", [
    (["--arms", "baseline,propsed"], "unknown arm 'propsed' (did you mean 'proposed'?)"),
    (["--arms", "baseline,proposed,baseline"], "arm 'baseline' is named twice"),
    (["--arms", "baseline,proposed", "--reference", "reactive"], "the reference arm 'reactive' is not among"),
    (["--arms", "proposed,reactive", "--reference", "reactiv"], "(did you mean 'reactive'?)"),
    (["--arms", "baseline,,proposed"], "comma-separated"),
])
def test_bad_arm_lists_exit_2_naming_file_key_and_culprit(tmp_path: Path, capsys: pytest.CaptureFixture[str],
                                                          argv: list[str], needle: str) -> None:
    path = _short(tmp_path)
    assert main(["compare", str(path), "--trials", "2", "--no-progress", *argv]) == 2
    err = capsys.readouterr().err
    assert needle in err and "Traceback" not in err
    if "comma" not in needle:
        assert str(path) in err and ("--arms" in err or "--reference" in err)


def test_unknown_key_in_an_arm_block_names_the_key_path(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    path = _short(tmp_path, arms={"mine": {"enginee": "exact"}})
    assert main(["compare", str(path), "--trials", "2", "--no-progress"]) == 2
    err = capsys.readouterr().err
    assert "arms.mine.enginee" in err and "did you mean 'engine'" in err and str(path) in err


def test_a_scenario_arm_may_not_take_a_registered_name(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    path = _short(tmp_path, arms={"proposed": {"bias": False}})
    assert main(["compare", str(path), "--trials", "2", "--no-progress"]) == 2
    err = capsys.readouterr().err
    assert "arms.proposed" in err and "already registered by plugin 'arms'" in err


def test_duplicate_arm_keys_in_the_file_are_refused(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    path = _short(tmp_path)
    path.write_text(path.read_text() + "arms:\n  mine: {bias: false}\n  mine: {bias: true}\n")
    assert main(["compare", str(path), "--trials", "2", "--no-progress"]) == 2
    assert "duplicate key 'mine'" in capsys.readouterr().err


def test_run_and_explain_refuse_an_unknown_arm(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    path = _short(tmp_path)
    for cmd in ("run", "explain"):
        assert main([cmd, str(path), "--arm", "oracle"]) == 2
        assert "did you mean 'oracle-bias'" in capsys.readouterr().err


def test_a_missing_model_file_in_an_arm_names_the_arm(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    path = _short(tmp_path, arms={"mine": {"bayesian_network": "nowhere.yaml"}})
    assert main(["run", str(path), "--arm", "mine"]) == 2
    assert "arms.mine.bayesian_network" in capsys.readouterr().err


# -- scenario arms ----------------------------------------------------------------------


def test_a_scenario_arm_without_bias_is_the_baseline_on_the_same_seeds(tmp_path: Path) -> None:
    path = _short(tmp_path, arms={"no-bias": {"bias": False, "description": "β off"},
                                  "slow": {"parameters": {"theta": 30.0}, "engine": "exact"}})
    s = load_scenario(path)
    assert arm_names(s) == sorted(set(FIVE) | {"no-bias", "slow"} | set(get_host().names("arm")))
    res = run_trials(s, ["baseline", "no-bias"], trials=4, seed=3, jobs=1)
    by = {arm: [r.summary for r in res if r.arm == arm] for arm in ("baseline", "no-bias")}
    strip = [{k: v for k, v in x.items() if k != "arm"} for x in by["baseline"]]
    assert strip == [{k: v for k, v in x.items() if k != "arm"} for x in by["no-bias"]]
    assert {x["arm"] for x in by["no-bias"]} == {"no-bias"}
    slow = build_arm(s, "slow")
    try:
        # the arm's parameters are merged into the controller's: θ changed, the rest kept
        base = load_behavior_network(MODELS / "paper_bn.yaml").parameters
        assert slow.spec.parameters.theta == 30.0 and slow.spec.parameters.phi == base.phi
        assert slow.engine is not None and slow.bias == "bayes"
    finally:
        slow.close()


class _FirstTick(Exception):
    pass


def test_every_arm_starts_trial_k_from_the_same_layout_for_any_jobs(tmp_path: Path) -> None:
    s = load_scenario(_short(tmp_path, time_limit=1.5))
    one = run_trials(s, FIVE, trials=2, seed=9, jobs=1)
    two = run_trials(s, FIVE, trials=2, seed=9, jobs=2)
    assert [r.summary for r in one] == [r.summary for r in two]
    seeds = trial_seeds(9, 2)
    for arm in FIVE:
        assert [r.seed for r in one if r.arm == arm] == seeds
    # the same start: every arm's first tick sees the world in one state
    starts: dict[int, set[str]] = {seed: set() for seed in seeds}
    for arm in FIVE:
        c = build_arm(s, arm)
        try:
            for seed in seeds:
                def first(row: dict[str, Any], seed: int = seed) -> None:
                    starts[seed].add(json.dumps(row["truth"]))
                    raise _FirstTick

                with pytest.raises(_FirstTick):
                    c.run(seed, on_tick=first, truth=True)
        finally:
            c.close()
    assert all(len(v) == 1 for v in starts.values()) and starts[seeds[0]] != starts[seeds[1]]


# -- the reference arms -----------------------------------------------------------------


def test_fixed_ties_keep_choosing_one_turn_where_maes_alternates() -> None:
    spec = load_behavior_network(MODELS / "paper_bn.yaml")
    host = get_host()
    state = {"near_obstacle", "shade_area", "obstacle_front", "near_light"}
    picks = {}
    for dyn in ("maes", "maes-fixed-ties"):
        net = host.get("dynamics", dyn).factory(spec)
        net.reset()
        picks[dyn] = [net.step(state).selected for _ in range(12)]
    turns = ("turn_left", "turn_right")
    maes_turns = [p for p in picks["maes"] if p in turns]
    fixed_turns = [p for p in picks["maes-fixed-ties"] if p in turns]
    # the two turns are symmetric: maes's winner reset hands the next tick to the other one
    assert maes_turns and all(a != b for a, b in zip(maes_turns, maes_turns[1:]))
    assert fixed_turns and set(fixed_turns) == {"turn_left"}  # the first name, every time
    # with a bias the tie is gone and both dynamics follow it
    for dyn in ("maes", "maes-fixed-ties"):
        net = host.get("dynamics", dyn).factory(spec)
        net.reset()
        sel = [net.step(state, {"turn_right": 30.0}).selected for _ in range(6)]
        assert "turn_right" in sel and "turn_left" not in sel


def _ir(**sensors: float) -> np.ndarray:
    ir = np.zeros(8)
    for k, v in sensors.items():
        ir[int(k[1:])] = v
    return ir


def test_reactive_pushes_away_from_obstacles_and_pulls_toward_the_light() -> None:
    r = Reactive()
    dark = np.zeros(8)
    light_ahead = np.array([0, 0, 500, 500, 0, 0, 0, 0], dtype=float)
    c = r.command({"ir": dark, "light": light_ahead}, 0.1)
    assert c.left == pytest.approx(c.right) and c.left == pytest.approx(0.1)  # straight at full speed
    light_left = np.array([500, 0, 0, 0, 0, 0, 0, 0], dtype=float)
    c = r.command({"ir": dark, "light": light_left}, 0.1)
    assert c.right > c.left  # turns left, toward it
    c = r.command({"ir": _ir(s0=900, s1=600), "light": light_ahead}, 0.1)
    assert c.left > c.right  # obstacle on the left: turns right
    c = r.command({"ir": _ir(s4=600, s5=900), "light": light_ahead}, 0.1)
    assert c.right > c.left  # on the right: turns left
    c = r.command({"ir": _ir(s2=800, s3=800), "light": light_ahead}, 0.1)
    assert c.left > c.right and abs(c.left + c.right) / 2 < 0.1  # dead ahead: slows and takes its side (right)
    assert abs(c.left) <= 0.1 + 1e-12 and abs(c.right) <= 0.1 + 1e-12


def test_reactive_arm_has_no_networks_and_drives_alone(tmp_path: Path) -> None:
    s = load_scenario(_short(tmp_path, "static_only", time_limit=3))
    c = build_arm(s, "reactive")
    try:
        assert c.network is None and c.engine is None and c.model is None
        rows: list[dict[str, Any]] = []
        summary = c.run(1, on_tick=rows.append).summary
        assert summary["arm"] == "reactive" and set(summary["behaviors"]) == {"reactive"}
        assert all(r["record"] is None and r["bias"] == {} for r in rows)
    finally:
        c.close()


def test_oracle_bias_infers_from_the_ground_truth(tmp_path: Path) -> None:
    s = load_scenario(_short(tmp_path, "head_on_slow", time_limit=8))
    c = build_arm(s, "oracle-bias")
    try:
        rows: list[dict[str, Any]] = []
        c.run(s.seed, on_tick=rows.append, truth=True)
    finally:
        c.close()
    states = c.model.node("position_of_obstacles").states
    seen = set()
    for row in rows:
        # the posterior of the situation node is the truth, certain (hard evidence)
        truth = row["truth"]
        bodies = [b for b in (truth["moving"], truth["static"]) if b is not None]
        near = min(bodies, key=lambda b: b["distance"])
        expected = near["sector"] if near["distance"] <= 0.05 else "none"
        post = row["posteriors"]["position_of_obstacles"]
        assert states[int(np.argmax(post))] == expected and max(post) == pytest.approx(1.0)
        seen.add(expected)
    assert "front" in seen and "none" in seen  # the obstacle came into range head on


# -- statistics -------------------------------------------------------------------------


def _holm_step_down(p: list[float], alpha: float) -> set[int]:
    """Holm's procedure as defined: reject in ascending order while p_(k) <= alpha / (m - k)."""
    m = len(p)
    rejected: set[int] = set()
    for k, i in enumerate(sorted(range(m), key=lambda i: p[i])):
        if p[i] <= alpha / (m - k):
            rejected.add(i)
        else:
            break
    return rejected


@given(st.lists(st.floats(0.0, 1.0), min_size=1, max_size=6))
def test_holm_adjusted_p_values_reject_exactly_what_the_procedure_rejects(p: list[float]) -> None:
    adj = holm_adjust(p)
    assert all(a >= x - 1e-15 and a <= 1.0 for a, x in zip(adj, p))
    for alpha in sorted(set(p) | {0.01, 0.05, 0.5}):
        if alpha <= 0:
            continue
        # ties between alpha and an adjusted p are float-rounding questions: skip them
        if any(abs(a - alpha) < 1e-12 for a in adj):
            continue
        assert {i for i, a in enumerate(adj) if a <= alpha} == _holm_step_down(p, alpha)


def test_holm_hand_worked() -> None:
    assert holm_adjust([0.01, 0.04, 0.03]) == pytest.approx([0.03, 0.06, 0.06])
    assert holm_adjust([0.5]) == [0.5]


def _result(arm: str, k: int, outcome: str) -> experiment.TrialResult:
    return experiment.TrialResult(arm, k, k, {"outcome": outcome, "time_s": 10.0, "path_length_m": 1.0,
                                               "min_clearance_m": 0.01, "collided_with": None})


def test_pairwise_table_against_the_reference_with_holm() -> None:
    counts = {"baseline": 5, "proposed": 9, "reactive": 8, "oracle-bias": 10}
    res = [_result(a, k, "success" if k < n else "timeout") for a, n in counts.items() for k in range(10)]
    stats = compare_statistics(res, list(counts), reference="reactive")
    assert stats["reference"] == "reactive"
    assert stats["fisher_p"] == pytest.approx(fisher_exact_p(5, 10, 9, 10))  # baseline vs proposed, raw
    rows = {r["arm"]: r for r in stats["pairwise"]}
    assert set(rows) == {"baseline", "proposed", "oracle-bias"}
    raw = [fisher_exact_p(counts[a], 10, 8, 10) for a in ("baseline", "proposed", "oracle-bias")]
    for a, p, h in zip(("baseline", "proposed", "oracle-bias"), raw, holm_adjust(raw)):
        assert rows[a]["fisher_p"] == pytest.approx(p) and rows[a]["p_holm"] == pytest.approx(h)
        assert rows[a]["difference"] == pytest.approx((counts[a] - 8) / 10)
    # without the paper's pair there is no fisher_p
    assert compare_statistics(res, ["reactive", "oracle-bias"])["fisher_p"] is None


# -- expectations -----------------------------------------------------------------------


def test_expect_any_arm_and_a_margin_over_a_named_arm(tmp_path: Path) -> None:
    path = _short(tmp_path, expect={"trials": 4, "arm": "oracle-bias", "min_margin": 0.5,
                                    "margin_over": "baseline-tiebreak"})
    s = load_scenario(path)
    (batch,) = plan_batches(s)
    assert batch.arms == ("baseline-tiebreak", "oracle-bias")
    ok = {"oracle-bias": [{"outcome": "success"}] * 4, "baseline-tiebreak": [{"outcome": "timeout"}] * 4}
    assert trial_failures(s.expect, ok) == []
    bad = {"oracle-bias": [{"outcome": "success"}] * 2 + [{"outcome": "timeout", "seed": 1}] * 2,
           "baseline-tiebreak": [{"outcome": "success"}, {"outcome": "timeout"}] * 2}
    (msg,) = trial_failures(s.expect, bad)
    assert "oracle-bias - baseline-tiebreak +0.000" in msg
    bad_name = load_scenario(_short(tmp_path, expect={"trials": 4, "arm": "oracle"}))
    with pytest.raises(ValueError, match="did you mean 'oracle-bias'"):
        plan_batches(bad_name)


def test_check_arms_accepts_scenario_arms(tmp_path: Path) -> None:
    s = load_scenario(_short(tmp_path, arms={"mine": {"bias": False}}))
    check_arms(s, ["mine", "proposed"], reference="mine")
    with pytest.raises(InputError):
        check_arms(s, ["mine", "proposed"], reference="baseline")


def test_five_arms_end_to_end_table_and_json(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    path = _short(tmp_path, time_limit=3)
    out = tmp_path / "res"
    assert main(["compare", str(path), "--arms", ",".join(FIVE), "--trials", "2", "--jobs", "1", "--no-progress",
                 "--out", str(out), "--truth"]) == 0
    table = capsys.readouterr().out
    for arm in FIVE:
        assert f"\n{arm}" in table
    assert "Holm-adjusted over 4 tests" in table
    summary = json.loads((out / "summary.json").read_text())
    assert list(summary["arms"]) == FIVE and len(summary["pairwise"]) == 4
    assert summary["fisher_p"] is not None and summary["reference"] == "baseline"
    assert {json.loads(line)["arm"] for line in (out / "trials.jsonl").read_text().splitlines()} == set(FIVE)
    assert len(summary["traces"]) == 2 * len(FIVE)
    for name in summary["traces"]:  # --truth: every traced row carries the ground truth
        rows = [json.loads(line) for line in (out / name).read_text().splitlines()]
        assert rows and all(r["truth"]["static"] is not None for r in rows)
    # the per-trial figures for any two arms
    assert main(["plot", str(out), "--arms", "reactive,oracle-bias"]) == 0
    assert (out / "fig3_behaviors_angles.png").is_file() and (out / "fig4_trajectory.png").is_file()
    assert main(["plot", str(out), "--arms", "reactive,oracle"]) == 2
    assert "did you mean 'oracle-bias'" in capsys.readouterr().err
    assert list(summary["arm_descriptions"]) == FIVE and all(summary["arm_descriptions"].values())


def test_explain_an_arm_without_networks(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    path = _short(tmp_path, time_limit=2)
    assert main(["explain", str(path), "--arm", "reactive", "--json"]) == 0
    doc = json.loads(capsys.readouterr().out)
    assert doc["arm"] == "reactive" and doc["modules"] == [] and doc["running"] == "reactive"
    assert "no behavior network" in doc["reason"]
    assert main(["explain", str(path), "--arm", "oracle-bias", "--tick", "3"]) == 0
    out = capsys.readouterr().out
    assert "oracle-bias arm, tick 3" in out and "effect nodes (Bayesian posteriors)" in out
