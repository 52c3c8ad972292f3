"""The pomegranate engine against brute-force enumeration of the joint.

pomegranate models are built sparingly here (torch-backed belief propagation is slow to
start): a handful of networks, hypothesis with few examples.
"""

from __future__ import annotations

import subprocess
import sys
import warnings

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from bayesarb.bayesnet import Evidence, bayesnet_from_dict
from bayesarb.errors import EvidenceError, ImpossibleEvidenceError, InputError
from bayesarb.plugins import get_host
from bayesarb.testing.engine import (
    brute_force_posteriors,
    impossible_evidence_network,
    random_loopy_network,
    random_polytree,
    sample_assignment,
)
from bayesarb_pomegranate.engine import PomegranateEngine, _virtual_table


def _max_diff(a, b) -> float:
    return max(float(np.max(np.abs(np.asarray(a[k]) - np.asarray(b[k])))) for k in b)


# A child with two parents of different cardinalities (2 and 3) and an asymmetric CPT,
# plus a child of two 3-state parents, where a swapped axis order fits the shapes.
AXIS_NET = bayesnet_from_dict({
    "name": "axes",
    "nodes": [
        {"name": "a", "states": ["a0", "a1"], "cpt": [0.3, 0.7]},
        {"name": "b", "states": ["b0", "b1", "b2"], "cpt": [0.5, 0.2, 0.3]},
        {"name": "e", "states": ["e0", "e1", "e2"], "cpt": [0.1, 0.6, 0.3]},
        {"name": "c", "states": ["c0", "c1"], "parents": ["a", "b"],
         "cpt": [[[0.9, 0.1], [0.6, 0.4], [0.2, 0.8]],
                 [[0.05, 0.95], [0.7, 0.3], [0.45, 0.55]]]},
        {"name": "d", "states": ["d0", "d1"], "parents": ["e", "b"],
         "cpt": [[[0.99, 0.01], [0.5, 0.5], [0.1, 0.9]],
                 [[0.2, 0.8], [0.3, 0.7], [0.95, 0.05]],
                 [[0.6, 0.4], [0.01, 0.99], [0.4, 0.6]]]},
    ],
})


@pytest.fixture(scope="module")
def axis_engine() -> PomegranateEngine:
    return PomegranateEngine(AXIS_NET)


@pytest.mark.parametrize("evidence", [
    None,
    Evidence(hard={"c": "c1"}),
    Evidence(hard={"d": "d0", "c": "c0"}),
])
def test_axis_order_matches_brute_force(axis_engine, evidence):
    got = axis_engine.posteriors(evidence)
    assert _max_diff(got, brute_force_posteriors(AXIS_NET, evidence)) < 1e-9


def test_a_transposed_build_is_a_different_model():
    """Adding d's edges in the other order (b before e) is accepted by pomegranate and
    answers for another model: the order our engine uses is what makes it right."""
    import torch
    from pomegranate.bayesian_network import BayesianNetwork
    from pomegranate.distributions import Categorical, ConditionalCategorical

    def build(order):
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            dists = {n.name: (ConditionalCategorical([torch.tensor(n.cpt, dtype=torch.float64)]) if n.parents
                              else Categorical(torch.tensor(n.cpt[None, :], dtype=torch.float64)))
                     for n in AXIS_NET.nodes}
            edges = [(dists["a"], dists["c"]), (dists["b"], dists["c"])]
            edges += [(dists[p], dists["d"]) for p in order]
            net = BayesianNetwork([dists[n] for n in AXIS_NET.node_names], edges, max_iter=30, tol=0.0)
            x = torch.masked.MaskedTensor(torch.zeros(1, 5, dtype=torch.int64), torch.zeros(1, 5, dtype=torch.bool))
            return {n: t[0].double().numpy() for n, t in zip(AXIS_NET.node_names, net.predict_proba(x))}

    truth = brute_force_posteriors(AXIS_NET)
    assert _max_diff(build(["e", "b"]), truth) < 1e-6
    assert _max_diff(build(["b", "e"]), truth) > 1e-2


@settings(max_examples=6)
@given(seed=st.integers(0, 2**31 - 1))
def test_hard_and_soft_evidence_on_polytrees_match_brute_force(seed):
    rng = np.random.default_rng(seed)
    model = random_polytree(rng, int(rng.integers(4, 8)))
    engine = PomegranateEngine(model)
    sample = sample_assignment(model, rng)
    names = list(rng.permutation(model.node_names))
    hard = {n: model.node(n).states[sample[n]] for n in names[:2]}
    soft = {n: rng.uniform(0.0, 1.0, model.node(n).cardinality).tolist() for n in names[2:4]}
    soft = {n: v if max(v) > 0 else [1.0] * len(v) for n, v in soft.items()}
    for ev in (Evidence(hard=hard), Evidence(hard=hard, soft=soft)):
        got = engine.posteriors(ev)
        assert _max_diff(got, brute_force_posteriors(model, ev)) < 1e-5
        for n, s in ev.hard.items():
            assert got[n].tolist() == list(np.eye(model.node(n).cardinality)[model.node(n).states.index(s)])


@settings(max_examples=50)
@given(st.lists(st.lists(st.floats(0.0, 10.0), min_size=3, max_size=3).filter(lambda r: max(r) > 0),
                min_size=1, max_size=6))
def test_virtual_evidence_table_is_a_cpt_with_columns_proportional_to_likelihoods(rows):
    likelihood = np.array(rows)
    table = _virtual_table(likelihood)
    assert table.shape == (3, len(rows) + 1)
    assert np.all(table >= 0) and np.all(table <= 1)
    assert np.allclose(table.sum(axis=1), 1.0)
    for r, row in enumerate(likelihood):
        column = table[:, r]
        assert np.allclose(column / column.max(), row / row.max())


def test_loopy_network_error_is_measured_and_engine_says_approximate():
    # A diamond a -> b, c -> d: belief propagation treats b and c as independent at d.
    model = bayesnet_from_dict({
        "name": "diamond",
        "nodes": [
            {"name": "a", "states": ["0", "1"], "cpt": [0.7, 0.3]},
            {"name": "b", "states": ["0", "1"], "parents": ["a"], "cpt": [[0.9, 0.1], [0.2, 0.8]]},
            {"name": "c", "states": ["0", "1"], "parents": ["a"], "cpt": [[0.85, 0.15], [0.1, 0.9]]},
            {"name": "d", "states": ["0", "1"], "parents": ["b", "c"],
             "cpt": [[[0.9, 0.1], [0.2, 0.8]], [[0.3, 0.7], [0.95, 0.05]]]},
        ],
    })
    engine = PomegranateEngine(model)
    assert engine.exact is False and engine.metadata["exact"] is False
    assert engine.metadata["polytree"] is False and engine.max_iter >= 50
    prior = engine.posteriors()
    # By hand: P(b) = [.69, .31], P(c) = [.625, .375] (exact), and belief propagation's
    # P(d=0) = sum_bc P(d=0|b,c) P(b) P(c) = .60844, while the truth is .757275.
    assert prior["d"][0] == pytest.approx(0.608438, abs=1e-5)
    assert brute_force_posteriors(model)["d"][0] == pytest.approx(0.757275, abs=1e-9)
    ev = Evidence(hard={"d": "0"})
    error = _max_diff(engine.posteriors(ev), brute_force_posteriors(model, ev))
    print(f"loopy belief propagation error on the diamond, d=0 observed: {error:.3e}")
    assert 1e-3 < error < 0.5


def test_batch_is_one_predict_proba_call_and_equals_rows(monkeypatch):
    rng = np.random.default_rng(7)
    model = random_polytree(rng, 6, one_state=False)
    engine = PomegranateEngine(model)
    calls = []
    from pomegranate.bayesian_network import BayesianNetwork

    original = BayesianNetwork.predict_proba

    def counting(self, X):
        calls.append(X.shape[0])
        return original(self, X)

    monkeypatch.setattr(BayesianNetwork, "predict_proba", counting)
    rows = [Evidence(hard={"n3": model.node("n3").states[sample_assignment(model, rng)["n3"]]},
                     soft={"n0": rng.uniform(0.05, 1, model.node("n0").cardinality).tolist()})
            for _ in range(40)]
    batched = engine.posteriors_batch(model.batch(rows))
    assert calls == [40]
    for r in (0, 17, 39):
        single = engine.posteriors(rows[r])
        assert _max_diff({k: v[r] for k, v in batched.items()}, single) < 1e-9
        assert _max_diff(single, brute_force_posteriors(model, rows[r])) < 1e-5
    calls.clear()
    chunked = PomegranateEngine(model, max_batch=16).posteriors_batch(model.batch(rows))
    assert calls == [16, 16, 8]
    assert _max_diff(chunked, batched) < 1e-9


def test_no_warnings_reach_the_user(recwarn):
    warnings.simplefilter("always")
    model, _ = impossible_evidence_network()
    engine = PomegranateEngine(model)
    engine.posteriors(Evidence(soft={"a": [0.2, 1.0]}))
    engine.posteriors_batch(model.batch([Evidence(hard={"c": "x"})] * 3))
    assert [str(w.message) for w in recwarn] == []


def test_plugin_import_is_light_and_first_use_is_silent():
    code = (
        "import sys, bayesarb_pomegranate\n"
        "assert 'torch' not in sys.modules and 'pomegranate' not in sys.modules, 'heavy import at plugin import'\n"
        "from bayesarb.testing.engine import impossible_evidence_network\n"
        "from bayesarb.bayesnet import Evidence\n"
        "engine = bayesarb_pomegranate.create_engine(impossible_evidence_network()[0])\n"
        "assert 'torch' not in sys.modules\n"
        "print(engine.posteriors(Evidence(soft={'a': [1.0, 0.5]}))['a'].round(6).tolist())\n"
    )
    proc = subprocess.run([sys.executable, "-W", "always", "-c", code], capture_output=True, text=True, timeout=120)
    assert proc.returncode == 0, proc.stderr
    assert proc.stderr == ""
    # P(a) = [0.3, 0.7] times [1, 0.5] -> [0.3, 0.35] / 0.65
    assert proc.stdout.strip() == str([round(0.3 / 0.65, 6), round(0.35 / 0.65, 6)])


def test_impossible_and_bad_evidence():
    model, impossible = impossible_evidence_network()
    engine = PomegranateEngine(model)
    with pytest.raises(ImpossibleEvidenceError):
        engine.posteriors(impossible)
    with pytest.raises(ImpossibleEvidenceError, match="row 1"):
        engine.posteriors_batch(model.batch([Evidence(hard={"a": "on", "b": "on"}), impossible]))
    with pytest.raises(InputError, match="did you mean 'b'"):
        engine.posteriors(Evidence(hard={"bb": "on"}))
    with pytest.raises(EvidenceError):
        engine.posteriors(Evidence(soft={"c": [1.0, 2.0]}))


def test_options_are_checked():
    model, _ = impossible_evidence_network()
    with pytest.raises(InputError, match="did you mean 'max_iter'"):
        PomegranateEngine(model, max_iters=3)
    with pytest.raises(InputError, match="max_iter"):
        PomegranateEngine(model, max_iter=0)
    with pytest.raises(InputError, match="tol"):
        PomegranateEngine(model, tol=-1.0)
    engine = PomegranateEngine(model, max_iter=7, tol=1e-4)
    assert (engine.max_iter, engine.tol) == (7, 1e-4)
    assert engine.metadata["max_iter"] == 7


def test_one_state_nodes_and_loopy_nodes_are_handled():
    rng = np.random.default_rng(3)
    model = bayesnet_from_dict({
        "name": "single",
        "nodes": [
            {"name": "k", "states": ["only"], "cpt": [1.0]},
            {"name": "a", "states": ["0", "1"], "parents": ["k"], "cpt": [[0.2, 0.8]]},
            {"name": "b", "states": ["0", "1", "2"], "parents": ["a", "k"], "cpt": [[[0.1, 0.2, 0.7]], [[0.5, 0.25, 0.25]]]},
        ],
    })
    engine = PomegranateEngine(model)
    ev = Evidence(hard={"k": "only"}, soft={"b": [0.1, 1.0, 0.3]})
    got = engine.posteriors(ev)
    assert got["k"].tolist() == [1.0]
    assert _max_diff(got, brute_force_posteriors(model, ev)) < 1e-9
    loopy = random_loopy_network(rng, 5)
    err = _max_diff(PomegranateEngine(loopy).posteriors(), brute_force_posteriors(loopy))
    assert err < 0.2  # approximate, but a sane approximation


def test_registered_as_approximate():
    item = get_host().get("engine", "pomegranate")
    assert item.metadata["exact"] is False
    assert item.factory.__module__ == "bayesarb_pomegranate"
