"""Trial seeding, ordering across processes and error reporting of ``run_trials``."""

from __future__ import annotations

from pathlib import Path
from typing import Any

import pytest
from test_experiment_fakes import FakeController, fake_factory, write_fake_scenario

from bayesarb.errors import InputError, ModelError
from bayesarb.experiment import TrialFailed, compare_statistics, run_trials, trial_seeds
from bayesarb.scenario import load_scenario


@pytest.fixture()
def scenario(tmp_path: Path) -> Any:
    return load_scenario(write_fake_scenario(tmp_path))


def test_trial_seeds_derivation() -> None:
    import numpy as np

    s = trial_seeds(7, 50)
    assert len(s) == len(set(s)) == 50
    assert all(0 <= x < 2**31 for x in s)
    # the documented derivation, recomputed independently
    words = np.random.SeedSequence(7).generate_state(50, dtype=np.uint32)
    assert s == [int(w) % 2**31 for w in words]
    assert trial_seeds(7, 20) == s[:20]  # a prefix of the longer list
    assert not set(trial_seeds(8, 50)) & set(s)  # nearby base seeds share no trial
    assert trial_seeds(7, 0) == []
    with pytest.raises(InputError):
        trial_seeds(-1, 3)


def test_both_arms_get_the_same_seeds_in_order(scenario: Any) -> None:
    res = run_trials(scenario, trials=9, seed=3, jobs=1, controller_factory=fake_factory)
    base = [r.seed for r in res if r.arm == "baseline"]
    prop = [r.seed for r in res if r.arm == "proposed"]
    assert base == prop == trial_seeds(3, 9)
    assert [r.arm for r in res] == ["baseline"] * 9 + ["proposed"] * 9
    assert all(r.summary["seed"] == r.seed and r.summary["arm"] == r.arm for r in res)


def test_default_seed_is_the_scenarios(scenario: Any) -> None:
    res = run_trials(scenario, trials=2, jobs=1, controller_factory=fake_factory)
    assert [r.seed for r in res[:2]] == trial_seeds(scenario.seed, 2)


def test_one_controller_per_arm_is_reused(scenario: Any) -> None:
    FakeController.built.clear()
    run_trials(scenario, trials=5, seed=0, jobs=1, controller_factory=fake_factory)
    assert sorted(FakeController.built) == ["baseline", "proposed"]


@pytest.mark.parametrize("jobs", [2, 3])
def test_results_do_not_depend_on_jobs(scenario: Any, jobs: int) -> None:
    one = run_trials(scenario, trials=13, seed=5, jobs=1, trace_trials=2, controller_factory=fake_factory)
    many = run_trials(scenario, trials=13, seed=5, jobs=jobs, trace_trials=2, controller_factory=fake_factory)
    assert [r.to_json() for r in one] == [r.to_json() for r in many]
    assert [r.trace for r in one] == [r.trace for r in many]
    assert compare_statistics(one) == compare_statistics(many)


def test_first_trials_carry_traces(scenario: Any) -> None:
    res = run_trials(scenario, trials=5, seed=1, jobs=1, trace_trials=2, controller_factory=fake_factory)
    with_trace = [(r.arm, r.index) for r in res if r.trace]
    assert with_trace == [("baseline", 0), ("baseline", 1), ("proposed", 0), ("proposed", 1)]


class _Exploding(FakeController):
    bad_seed: int = -1

    def run(self, seed: int, trace: bool = False, on_tick: Any = None, truth: bool = False) -> Any:
        if self.arm == "proposed" and seed == _Exploding.bad_seed:
            raise ZeroDivisionError("boom")
        return super().run(seed, trace, on_tick, truth)


def _exploding_factory(scenario: Any, arm: str) -> Any:
    return _Exploding(scenario, arm)


@pytest.mark.parametrize("jobs", [1, 2])
def test_a_failing_trial_names_arm_and_seed_and_keeps_the_others(scenario: Any, jobs: int) -> None:
    seeds = trial_seeds(2, 6)
    _Exploding.bad_seed = seeds[3]
    got: list[Any] = []
    with pytest.raises(TrialFailed) as info:
        run_trials(scenario, trials=6, seed=2, jobs=jobs, on_result=got.append, controller_factory=_exploding_factory)
    assert info.value.arm == "proposed" and info.value.seed == seeds[3]
    assert f"seed {seeds[3]}" in str(info.value) and "ZeroDivisionError: boom" in str(info.value)
    # the trials finished before the failure (in this process's order at least the earlier ones) were delivered
    assert ("baseline", seeds[3]) in {(r.arm, r.seed) for r in got}
    assert all(r.summary["seed"] == r.seed for r in got)


def _bad_input_factory(scenario: Any, arm: str) -> Any:
    raise ModelError("no such node", file="net.yaml", key_path="nodes[2]")


def test_bad_input_in_a_worker_is_an_input_error(scenario: Any) -> None:
    with pytest.raises(InputError, match=r"net.yaml: nodes\[2\]: no such node"):
        run_trials(scenario, trials=4, seed=0, jobs=2, controller_factory=_bad_input_factory)


def test_bad_arguments(scenario: Any) -> None:
    with pytest.raises(InputError):
        run_trials(scenario, trials=0, controller_factory=fake_factory)
    with pytest.raises(InputError):
        run_trials(scenario, trials=3, jobs=0, controller_factory=fake_factory)
    with pytest.raises(InputError, match="did you mean 'baseline'"):
        run_trials(scenario, arms=["baselin"], trials=3, controller_factory=fake_factory)
