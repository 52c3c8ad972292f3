"""Temporal (two-slice) networks: the loader, the exact engine's filter against
brute-force enumeration of the unrolled network, the refusals, `infer --sequence`."""

from __future__ import annotations

import json
import subprocess
import sys

import numpy as np
import pytest
from hypothesis import given, settings, strategies as st

from bayesarb.bayesnet import Evidence, bayesnet_from_dict, load_bayesnet
from bayesarb.errors import InputError, ModelError
from bayesarb.temporal import NEXT, PREV, unroll
from bayesarb.testing.engine import (
    brute_force_filter,
    brute_force_posteriors,
    check_engine,
    random_temporal_network,
)
from bayesarb_exact.engine import ExactEngine

TRACKER = "scenarios/examples/tracker.yaml"


def _rows(model, rng, ticks):
    rows = []
    for _ in range(ticks):
        soft = {n.name: rng.uniform(0.05, 1.0, n.cardinality).tolist()
                for n in model.slice_nodes if n.name.startswith("o") and rng.random() < 0.8}
        hard = {}
        if rng.random() < 0.25:
            n = model.slice_nodes[int(rng.integers(len(model.slice_nodes)))]
            if n.name not in soft:
                hard[n.name] = n.states[int(rng.integers(n.cardinality))]
        rows.append(Evidence(hard=hard, soft=soft))
    return rows


@settings(max_examples=25, deadline=None)
@given(seed=st.integers(0, 2**31 - 1), shape=st.sampled_from([(1, 1, 2), (2, 1, 2), (1, 2, 2), (1, 1, 3)]),
       ticks=st.integers(1, 6))
def test_filter_equals_unrolled_enumeration(seed, shape, ticks):
    rng = np.random.default_rng(seed)
    model = random_temporal_network(rng, *shape)
    rows = _rows(model, rng, ticks)
    want = brute_force_filter(model, rows)
    for compiled in (True, False):
        engine = ExactEngine(model, compiled=compiled)
        engine.reset()
        for t, ev in enumerate(rows):
            got = engine.posteriors(ev)
            for name, p in want[t].items():
                assert np.max(np.abs(got[name] - p)) <= 1e-9, (t, name, got[name], p)
        # the joint passed on is the joint of the carried nodes at the last tick, not
        # the product of their marginals
        post = brute_force_posteriors(
            unroll(model, ticks),
            Evidence(hard={f"{k}#{i}": v for i, e in enumerate(rows) for k, v in e.hard.items()},
                     soft={f"{k}#{i}": v for i, e in enumerate(rows) for k, v in e.soft.items()}))
        if len(model.temporal.carried) == 1:
            c = model.temporal.carried[0]
            assert np.allclose(engine.carried_joint, post[f"{c}#{ticks - 1}"], atol=1e-9)


def test_joint_is_carried_not_product_of_marginals():
    """Two carried nodes tied together by an observation: the next tick's prior must keep
    their correlation (the joint), which the product of marginals would lose."""
    model = load_bayesnet(TRACKER)
    rows = [Evidence(hard={"seen": "yes"}), Evidence(), Evidence(soft={"seen": [0.1, 1.0]})]
    engine = ExactEngine(model)
    engine.reset()
    for ev in rows:
        engine.posteriors(ev)
    joint = engine.carried_joint
    assert joint.shape == (2, 2)
    product = np.outer(joint.sum(axis=1), joint.sum(axis=0))
    assert np.max(np.abs(joint - product)) > 1e-3   # correlated: the product would be wrong
    want = brute_force_filter(model, rows)[-1]
    got = engine.posteriors(Evidence())  # one more tick from that joint
    want = brute_force_filter(model, rows + [Evidence()])[-1]
    for name in ("motion", "side", "seen"):
        assert np.allclose(got[name], want[name], atol=1e-12)


def test_reset_starts_from_the_initial_distributions():
    model = load_bayesnet(TRACKER)
    engine = ExactEngine(model)
    first = engine.posteriors(Evidence(hard={"seen": "yes"}))
    engine.posteriors(Evidence(hard={"seen": "no"}))
    engine.reset()
    again = engine.posteriors(Evidence(hard={"seen": "yes"}))
    for k in first:
        assert np.allclose(first[k], again[k], atol=0)
    # tick 0 by hand: prev ~ initial motion [0.6, 0.4], side uniform
    # P(motion_0=still) = 0.6*0.9 + 0.4*0.2 = 0.62 before the observation
    prior = ExactEngine(model).posteriors(None)
    assert prior["motion"][0] == pytest.approx(0.62, abs=1e-12)
    assert PREV not in prior and NEXT not in prior


def test_check_engine_tests_temporal_claims():
    report = check_engine(ExactEngine, n_polytrees=1, n_loopy=1)
    assert report.max_error_temporal is not None and report.max_error_temporal <= 1e-9
    assert "temporal networks filtered as the unrolled network" in report.checks

    class Forgetful(ExactEngine):  # claims temporal but answers every tick from the start
        def posteriors(self, evidence=None):
            self.reset()
            return super().posteriors(evidence)

    with pytest.raises(AssertionError, match="unrolled network"):
        check_engine(Forgetful, n_polytrees=1, n_loopy=0)

    class Static(ExactEngine):  # does not claim temporal: the base class refuses for it
        temporal = False

    assert "temporal networks refused" in check_engine(Static, n_polytrees=1, n_loopy=0).checks

    class Careless(Static):  # skips the base class's check and answers anyway
        def __init__(self, model, **options):
            t, model.temporal = model.temporal, None
            try:
                super().__init__(model, **options)
            finally:
                model.temporal = t

    with pytest.raises(AssertionError, match="must refuse"):
        check_engine(Careless, n_polytrees=1, n_loopy=0)


def test_pomegranate_refuses_temporal_networks():
    pytest.importorskip("pomegranate")
    from bayesarb_pomegranate.engine import PomegranateEngine

    with pytest.raises(ModelError, match="loopy belief propagation, not exact"):
        PomegranateEngine(load_bayesnet(TRACKER))


def test_batch_of_a_temporal_network_is_refused():
    model = load_bayesnet(TRACKER)
    with pytest.raises(InputError, match="one tick at a time"):
        ExactEngine(model).posteriors_batch(model.batch([Evidence(hard={"seen": "yes"})]))


BASE = {"name": "t", "temporal": {"carried": ["a"]}, "nodes": [
    {"name": "a", "states": ["x", "y"], "parents": ["a@prev"], "cpt": [[0.9, 0.1], [0.2, 0.8]]},
    {"name": "b", "states": ["x", "y"], "parents": ["a"], "cpt": [[0.9, 0.1], [0.2, 0.8]]}]}


@pytest.mark.parametrize("change, message", [
    (lambda d: d.pop("temporal"), "no 'temporal:' section"),
    (lambda d: d["temporal"].update(carried=["b"]), "not in temporal.carried"),
    (lambda d: d["temporal"].update(carried=["zz"]), "unknown carried node"),
    (lambda d: d["temporal"].update(initial={"a": [0.5, 0.6]}), "summing to 1"),
    (lambda d: d["temporal"].update(initial={"a": [1.0]}), "has 1 values"),
    (lambda d: d["temporal"].update(initial={"a": [True, False]}), r"temporal.initial.a: .*got \[True, False\]"),
    (lambda d: d["temporal"].update(initial={"a": ["0.5", "0.5"]}), r"temporal.initial.a: .*got \['0.5', '0.5'\]"),
    (lambda d: d["temporal"].update(bogus=1), "unknown key"),
    (lambda d: d["nodes"][0].update(cpt=[0.5, 0.5]), "expected \\[2, 2\\]"),
    (lambda d: d["nodes"][1].update(name="b@x"), "may not contain '@'"),
])
def test_loader_errors(change, message):
    import copy
    doc = copy.deepcopy(BASE)
    change(doc)
    with pytest.raises(InputError, match=message):
        bayesnet_from_dict(doc, file="t.yaml")


def test_to_dict_round_trips():
    model = bayesnet_from_dict(BASE)
    again = bayesnet_from_dict(model.to_dict())
    assert [n.name for n in again.nodes] == [n.name for n in model.nodes]
    assert again.temporal.carried == ("a",)


def _cli(*args):
    return subprocess.run([sys.executable, "-m", "bayesarb", *args], capture_output=True, text=True)


def test_infer_sequence_cli_matches_brute_force(tmp_path):
    seq = "scenarios/examples/tracker_sequence.yaml"
    out = _cli("infer", TRACKER, "--sequence", seq, "--json")
    assert out.returncode == 0, out.stderr
    doc = json.loads(out.stdout)
    assert doc["temporal"] and len(doc["ticks"]) == 4
    model = load_bayesnet(TRACKER)
    rows = [Evidence(hard={"seen": "yes"}), Evidence(soft={"seen": [0.2, 0.9]}), Evidence(),
            Evidence(hard={"seen": "no"})]
    want = brute_force_filter(model, rows)
    for t, tick in enumerate(doc["ticks"]):
        assert tick["marginals"]["motion"]["still"] == pytest.approx(want[t]["motion"][0], abs=1e-9)
    bad = tmp_path / "bad.yaml"
    bad.write_text("- {seen: \"yes\"}\n- {sen: \"no\"}\n")
    out = _cli("infer", TRACKER, "--sequence", str(bad))
    assert out.returncode == 2 and "[1].sen" in out.stderr and "Traceback" not in out.stderr
    bad.write_text("- {seen: [true, false]}\n")  # booleans are not likelihoods (they were read as 1 and 0)
    out = _cli("infer", TRACKER, "--sequence", str(bad))
    assert out.returncode == 2 and "Traceback" not in out.stderr, out.stderr
    assert "bad.yaml: [0].seen: soft evidence on 'seen' is not a list of numbers: [True, False]" in out.stderr
    out = _cli("infer", TRACKER, "--sequence", seq, "--engine", "pomegranate")
    assert out.returncode == 2 and "not exact" in out.stderr


def _two_chains(rng, tie):
    """Carried chains a and b, each with its own observed child; ``tie`` adds a node
    with both as parents (which joins them into one group)."""
    def cpt(*shape):
        t = rng.uniform(0.1, 1.0, shape)
        return (t / t.sum(axis=-1, keepdims=True)).tolist()

    nodes = [{"name": "a", "states": ["a0", "a1"], "parents": ["a@prev"], "cpt": cpt(2, 2)},
             {"name": "b", "states": ["b0", "b1"], "parents": ["b@prev"], "cpt": cpt(2, 2)},
             {"name": "oa", "states": ["n", "y"], "parents": ["a"], "cpt": cpt(2, 2)},
             {"name": "ob", "states": ["n", "y"], "parents": ["b"], "cpt": cpt(2, 2)}]
    if tie:
        nodes.append({"name": "both", "states": ["n", "y"], "parents": ["a", "b"], "cpt": cpt(2, 2, 2)})
    return bayesnet_from_dict({"name": "two chains", "temporal": {"carried": ["a", "b"], "initial": {
        "a": cpt(2), "b": cpt(2)}}, "nodes": nodes})


def test_carried_nodes_no_path_joins_are_carried_apart():
    """The motion model's chains: the motion class alone, the encounter filter with
    moving_away (yield_to joins them); the tracker's two nodes share a child."""
    from bayesarb.temporal import carried_groups

    motion = load_bayesnet("bayesarb:motion_bayes").temporal
    assert [[motion.carried[i] for i in g] for g in motion.groups] == [["obstacle"], ["encounter", "moving_away"]]
    assert motion.virtual == ((PREV, NEXT), ("@prev2", "@next2"))
    tracker = load_bayesnet(TRACKER)
    assert tracker.temporal.groups == ((0, 1),)
    rng = np.random.default_rng(0)
    for tie, want in ((False, ((0,), (1,))), (True, ((0, 1),))):
        model = _two_chains(rng, tie)
        assert model.temporal.groups == want
        assert carried_groups(model.temporal.slice_nodes, model.temporal.carried) == want


@settings(max_examples=20, deadline=None)
@given(seed=st.integers(0, 2**31 - 1), ticks=st.integers(1, 4), tie=st.booleans())
def test_chains_carried_apart_filter_as_the_unrolled_network(seed, ticks, tie):
    """Filtered marginals and the joint handed on, against brute force on the unrolled
    network (up to 4 ticks apart, 3 tied: the unrolled joint stays enumerable): the
    joint over both carried nodes at the last tick is read from a deterministic child of
    the two added to the unrolled network (so the check does not assume the product form
    it tests)."""
    from bayesarb.bayesnet import BayesianNetwork, Node

    ticks = min(ticks, 3) if tie else ticks
    rng = np.random.default_rng(seed)
    model = _two_chains(rng, tie)
    rows = []
    for _ in range(ticks):
        soft = {k: rng.uniform(0.05, 1.0, 2).tolist() for k in ("oa", "ob", "both")[: 3 if tie else 2]
                if rng.random() < 0.8}
        rows.append(Evidence(soft=soft))
    want = brute_force_filter(model, rows)
    engine = ExactEngine(model)
    engine.reset()
    for t, ev in enumerate(rows):
        got = engine.posteriors(ev)
        assert set(got) == {n.name for n in model.slice_nodes}
        for name, p in want[t].items():
            assert np.max(np.abs(got[name] - p)) <= 1e-9, (t, name)
    flat = unroll(model, ticks)
    last = ticks - 1
    pair = Node("pair", ("00", "01", "10", "11"), (f"a#{last}", f"b#{last}"), np.eye(4).reshape(2, 2, 4))
    joined = BayesianNetwork(list(flat.nodes) + [pair], name="unrolled with the pair")
    post = brute_force_posteriors(joined, Evidence(soft={f"{k}#{i}": v for i, e in enumerate(rows)
                                                         for k, v in e.soft.items()}))
    assert engine.carried_joint.shape == (2, 2)
    assert np.max(np.abs(engine.carried_joint.reshape(-1) - post["pair"])) <= 1e-9


def test_joint_state_names_stay_distinct_when_states_hold_the_separator():
    """Carried states joined with '|' ran ('x', 'y|w') and ('x|y', 'w') into one name
    'x|y|w'; the joint states are then named by index, and the filter is unchanged."""
    doc = {"name": "tj", "temporal": {"carried": ["a", "b"]}, "nodes": [
        {"name": "a", "states": ["x", "x|y"], "parents": ["a@prev"], "cpt": [[0.9, 0.1], [0.2, 0.8]]},
        {"name": "b", "states": ["y|w", "w"], "parents": ["b@prev", "a@prev"],
         "cpt": [[[0.9, 0.1], [0.2, 0.8]], [[0.5, 0.5], [0.3, 0.7]]]},
        {"name": "seen", "states": ["no", "yes"], "parents": ["a", "b"],
         "cpt": [[[0.8, 0.2], [0.6, 0.4]], [[0.3, 0.7], [0.1, 0.9]]]}]}
    model = bayesnet_from_dict(doc)
    prev = model.node(PREV)
    assert len(set(prev.states)) == len(prev.states) == 4 and prev.states == ("0|0", "0|1", "1|0", "1|1")
    rows = [Evidence(hard={"seen": "yes"}), Evidence(soft={"seen": [0.3, 1.0]}), Evidence(hard={"a": "x|y"})]
    engine = ExactEngine(model)
    engine.reset()
    want = brute_force_filter(model, rows)
    for t, ev in enumerate(rows):
        got = engine.posteriors(ev)
        for name in ("a", "b", "seen"):
            assert np.allclose(got[name], want[t][name], atol=1e-12)
