"""Properties of both dynamics on hypothesis-generated networks, states and biases,
and agreement of the plugins with the plain-Python loop references."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given, settings, strategies as st

from bayesarb.behaviornet import behavior_network_from_dict
from bayesarb.errors import InputError
from bayesarb.plugins import PluginHost
from bayesarb.testing import check_behavior_network
from bayesarb.testing.behaviornet import random_behavior_network
from bayesarb_maes import make_maes, make_min_cho
from bayesarb_maes.reference import ReferenceMaes, ReferenceMinCho

PROPS = [f"p{j}" for j in range(6)]
# random goals are often in no add list (and protected goals in no delete list): those warnings
# are the loader's business, not these tests
pytestmark = pytest.mark.filterwarnings("ignore::bayesarb.behaviornet.BehaviorNetworkWarning")

FACTORIES = {"maes": make_maes, "min-cho": make_min_cho}
REFERENCES = {"maes": ReferenceMaes, "min-cho": ReferenceMinCho}


def subsets(max_size: int):
    return st.lists(st.sampled_from(PROPS), max_size=max_size, unique=True)


@st.composite
def networks(draw, min_modules: int = 1, max_modules: int = 6):
    n = draw(st.integers(min_modules, max_modules))
    modules = [
        {"name": f"m{i}", "behavior": f"b{i}", "preconditions": draw(subsets(3)), "add": draw(subsets(3)),
         "delete": draw(subsets(2))}
        for i in range(n)
    ]
    goals = draw(st.dictionaries(st.sampled_from(PROPS), st.floats(0, 5), max_size=3))
    params = {
        "phi": draw(st.floats(0, 100)), "gamma": draw(st.floats(0.1, 100)), "delta": draw(st.floats(0, 100)),
        "pi": draw(st.floats(0.1, 100)), "theta": draw(st.floats(0.1, 300)), "xi": draw(st.floats(0, 100)),
    }
    doc = {"name": "h", "parameters": params, "goals": goals,
           "protected_goals": draw(subsets(2)), "modules": modules}
    return behavior_network_from_dict(doc, behaviors=[m["behavior"] for m in modules])


def runs(spec):
    """A sequence of (state, bias) inputs."""
    names = [m.name for m in spec.modules]
    bias = st.dictionaries(st.sampled_from(names), st.sampled_from([0.0, spec.parameters.xi]), max_size=len(names))
    return st.lists(st.tuples(subsets(6).map(frozenset), bias), min_size=1, max_size=8)


@st.composite
def network_and_inputs(draw, **kw):
    spec = draw(networks(**kw))
    return spec, draw(runs(spec))


@given(network_and_inputs())
def test_mean_is_pi_after_decay_and_everything_finite(case):
    spec, inputs = case
    net = make_maes(spec)
    for state, bias in inputs:
        rec = net.step(state, bias)
        decayed = [rec.components[m]["decayed"] for m in net.module_names]
        clipped = [rec.components[m]["clipped"] for m in net.module_names]
        assert all(c >= 0 for c in clipped)
        if sum(clipped) > 0:
            assert np.mean(decayed) == pytest.approx(spec.parameters.pi, rel=1e-9)
        else:
            assert all(d == 0 for d in decayed)
        for m in net.module_names:
            assert all(math.isfinite(v) for v in rec.components[m].values())
            assert rec.activation[m] == pytest.approx(rec.components[m]["decayed"] + bias.get(m, 0.0))


@pytest.mark.parametrize("dynamics", sorted(FACTORIES))
@given(case=network_and_inputs())
def test_selection_and_theta_rule(dynamics, case):
    spec, inputs = case
    net = FACTORIES[dynamics](spec)
    theta0 = spec.parameters.theta
    expected_theta = theta0
    for state, bias in inputs:
        rec = net.step(state, bias)
        assert all(math.isfinite(a) for a in rec.activation.values())
        assert rec.theta == pytest.approx(expected_theta, rel=1e-12)
        executable = {m.name for m in spec.modules if set(m.preconditions) <= state}
        assert {m for m, e in rec.executable.items() if e} == executable
        reach = rec.theta - 1e-9 * max(1.0, abs(rec.theta))  # α ≥ θ within the tie tolerance
        qualifying = [m for m in executable if rec.activation[m] >= reach]
        if rec.selected is None:
            assert not qualifying
            expected_theta = 0.9 * rec.theta  # exactly 10% less
        else:
            assert rec.selected in executable and rec.activation[rec.selected] >= reach
            assert rec.activation[rec.selected] >= max(rec.activation[m] for m in qualifying) - 1e-9 * max(
                1, abs(rec.activation[rec.selected]))
            expected_theta = theta0


@pytest.mark.parametrize("dynamics", sorted(FACTORIES))
@given(case=network_and_inputs(), perm_seed=st.integers(0, 2**32 - 1))
def test_renaming_and_reordering_keep_the_selected_behavior(dynamics, case, perm_seed):
    spec, inputs = case
    doc = spec.to_dict()
    order = np.random.default_rng(perm_seed).permutation(len(doc["modules"]))
    rename = {m["name"]: f"z{len(doc['modules']) - i:03d}" for i, m in enumerate(doc["modules"])}
    mods = []
    for k in order:
        m = dict(doc["modules"][k])
        m["name"] = rename[m["name"]]
        mods.append(m)
    other = behavior_network_from_dict({**doc, "modules": mods}, behaviors=[m["behavior"] for m in mods])
    a, b = FACTORIES[dynamics](spec), FACTORIES[dynamics](other)
    for state, bias in inputs:
        ra = a.step(state, bias)
        rb = b.step(state, {rename[k]: v for k, v in bias.items()})
        beh_a = None if ra.selected is None else spec.module(ra.selected).behavior
        beh_b = None if rb.selected is None else other.module(rb.selected).behavior
        assert beh_a == beh_b
        assert ra.theta == pytest.approx(rb.theta)
        for name, new in rename.items():
            assert ra.activation[name] == pytest.approx(rb.activation[new], rel=1e-9, abs=1e-9)


@pytest.mark.parametrize("dynamics", sorted(FACTORIES))
@given(case=network_and_inputs(), pick=st.integers(0, 100))
def test_a_large_enough_bias_wins_whenever_executable(dynamics, case, pick):
    spec, inputs = case
    p = spec.parameters
    n = len(spec.modules)
    target = spec.modules[pick % n]
    # larger than any D: maes keeps Σ D = nπ; min-cho's D is at most a sum of n·(φ+γ+δ) terms
    huge = 10 * n * (p.pi + p.theta + (1 + n) * (p.phi + p.gamma * (1 + sum(spec.goals.values())) + p.delta)) + 1
    net = FACTORIES[dynamics](spec)
    for state, _ in inputs:
        rec = net.step(state, {target.name: huge})
        if set(target.preconditions) <= state:
            assert rec.selected == target.name
        else:
            assert rec.selected != target.name


@pytest.mark.parametrize("dynamics", sorted(FACTORIES))
@given(case=network_and_inputs())
def test_plugins_equal_the_loop_reference(dynamics, case):
    spec, inputs = case
    fast, slow = FACTORIES[dynamics](spec), REFERENCES[dynamics](spec)
    for state, bias in inputs:
        rf, rs = fast.step(state, bias), slow.step(state, bias)
        assert rf.selected == rs["selected"]
        assert rf.theta == pytest.approx(rs["theta"])
        for m in fast.module_names:
            assert rf.activation[m] == pytest.approx(rs["activation"][m], rel=1e-9, abs=1e-9)
            if dynamics == "maes":
                for key, value in rs["components"][m].items():
                    assert rf.components[m][key] == pytest.approx(value, rel=1e-9, abs=1e-9), (m, key)


@pytest.mark.parametrize("dynamics", sorted(FACTORIES))
def test_plugins_equal_the_reference_on_a_larger_random_network(dynamics):
    spec = random_behavior_network(60, seed=3)
    fast, slow = FACTORIES[dynamics](spec), REFERENCES[dynamics](spec)
    rng = np.random.default_rng(1)
    props = sorted(spec.propositions)
    selections = 0
    for t in range(12):
        state = {q for q in props if rng.random() < 0.5}
        bias = {m.name: 30.0 for m in spec.modules if rng.random() < 0.1}
        rf, rs = fast.step(state, bias), slow.step(state, bias)
        assert rf.selected == rs["selected"]
        selections += rf.selected is not None
        assert [rf.activation[m] for m in fast.module_names] == pytest.approx(
            [rs["activation"][m] for m in fast.module_names], rel=1e-9, abs=1e-9)
    assert selections > 0  # the comparison covered selections, not only θ decay


def test_bad_bias_is_an_input_error():
    spec = random_behavior_network(5, seed=0)
    net = make_maes(spec)
    with pytest.raises(InputError, match="did you mean 'm1'"):
        net.step(set(), {"m11": 1.0})
    # a float, the common case, is checked for finiteness only; other values for their type too
    for bad in (float("nan"), float("inf"), -float("inf"), np.float64("nan"), True, "1.0", None):
        with pytest.raises(InputError, match="finite number"):
            net.step(set(), {"m1": bad})


def test_bias_of_every_number_type_enters_as_its_float_value():
    """int, numpy and Python floats give the same β: the tick's "bias" array holds them."""
    spec = random_behavior_network(5, seed=0)
    net = make_maes(spec)
    names = list(net.module_names)
    given = {names[0]: 2, names[1]: np.float64(-1.5), names[2]: 0.25, names[3]: np.int64(3)}
    record = net.step(set(), given)
    assert [record.components[m]["bias"] for m in names] == [2.0, -1.5, 0.25, 3.0, 0.0]
    with pytest.raises(InputError, match="not the string"):
        net.step("p1", None)


@settings(max_examples=25, deadline=None)
@given(seed=st.integers(0, 10_000), beta=st.floats(-80.0, 0.0), state_bits=st.integers(0, 2**6 - 1))
def test_a_negative_bias_is_clipped_at_zero(seed, beta, state_bits):
    """α = max(D + β, 0): against the same tick without β, on both step paths."""
    spec = random_behavior_network(6, seed=seed)
    props = sorted(spec.propositions)
    state = {p for k, p in enumerate(props) if state_bits >> k & 1}
    for size in (6, 40):  # the small-network path and the vectorized one
        spec_n = spec if size == 6 else random_behavior_network(size, seed=seed)
        target = spec_n.modules[0].name
        plain, biased = make_maes(spec_n), make_maes(spec_n)
        want = plain.step(state).activation
        got = biased.step(state, {target: beta}).activation
        assert got[target] == pytest.approx(max(want[target] + beta, 0.0), abs=1e-9)
        assert got[target] >= 0.0
        assert all(got[m] == pytest.approx(want[m], abs=1e-9) for m in want if m != target)


def test_unknown_propositions_in_the_state_are_ignored():
    spec = random_behavior_network(8, seed=2)
    a, b = make_maes(spec), make_maes(spec)
    state = {"p1", "p2"}
    for _ in range(4):
        assert a.step(state).activation == b.step(state | {"no_such_thing"}).activation


def _installed_dynamics():
    host = PluginHost()
    return [(name, host.get("dynamics", name).factory) for name in host.names("dynamics")]


@pytest.mark.parametrize("name,factory", _installed_dynamics(), ids=lambda v: v if isinstance(v, str) else "")
def test_every_installed_dynamics_passes_the_conformance_check(name, factory):
    report = check_behavior_network(factory)
    assert report.ticks > 0 and report.selections > 0 and len(report.networks) == 4


def test_both_builtin_dynamics_are_installed():
    assert {"maes", "min-cho"} <= {name for name, _ in _installed_dynamics()}


def test_conformance_check_catches_a_wrong_dynamics():
    from bayesarb_maes.dynamics import MaesNetwork

    class NoThetaDecay(MaesNetwork):
        name = "broken"

        def _finish(self, arrays, executable):
            theta = self.theta
            rec = super()._finish(arrays, executable)
            self.theta = theta  # forgets equation 5
            return rec

    with pytest.raises(AssertionError, match="θ rule"):
        check_behavior_network(NoThetaDecay)

    class PicksLowest(MaesNetwork):
        name = "broken2"

        def _finish(self, arrays, executable):
            rec = super()._finish(arrays, executable)
            ok = [m for m, e in rec.executable.items() if e]
            if rec.selected is not None and len(ok) > 1:
                rec.selected = min(ok, key=rec.activation.get)
            return rec

    with pytest.raises(AssertionError):
        check_behavior_network(PicksLowest)


def test_conformance_check_accepts_a_built_network():
    spec = random_behavior_network(10, seed=5)
    report = check_behavior_network(make_min_cho(spec))
    assert report.networks == [spec.name]
