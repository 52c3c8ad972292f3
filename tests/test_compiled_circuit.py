"""The exact engine's compiled path (the network polynomial and its derivatives) against
brute-force enumeration, against the junction-tree path on every network shipped in
scenarios/ and tests/, and the rules for when it answers."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from bayesarb.bayesnet import BayesianNetwork, Evidence, EvidenceBatch, bayesnet_from_dict, load_bayesnet
from bayesarb.errors import BayesarbError, ImpossibleEvidenceError, InputError
from bayesarb_exact.engine import COMPILED, JUNCTION_TREE, ExactEngine
from test_exact_engine import _fan_network, brute_force, networks, random_evidence

TOL = 1e-12
ROOT = Path(__file__).resolve().parents[1]
FORCED = {"circuit_limit": 10**9}  # every pattern with soft evidence gets a circuit


def _check(engine: ExactEngine, model: BayesianNetwork, hard: dict, soft: dict) -> None:
    truth, z = brute_force(model, hard, soft)
    ev = Evidence(hard=hard, soft=soft)
    if z == 0.0:
        with pytest.raises(ImpossibleEvidenceError, match="probability zero"):
            engine.posteriors(ev)
        assert engine.metadata["path"] == JUNCTION_TREE  # the junction tree says why
        return
    post = engine.posteriors(ev)  # the first time a tuple of hard states is seen: junction tree
    for name in model.node_names:
        np.testing.assert_allclose(post[name], truth[name], atol=TOL, rtol=0, err_msg=name)
    post = engine.posteriors(ev)  # from the second on: the circuit
    plan = engine.plan_for(ev)
    if soft and z > 1e-200:
        assert plan.circuit is not None, plan.why_not
        assert engine.metadata["path"] == COMPILED
    for name in model.node_names:
        np.testing.assert_allclose(post[name], truth[name], atol=TOL, rtol=0, err_msg=name)
    for name, state in hard.items():
        onehot = np.zeros(model.node(name).cardinality)
        onehot[model.node(name).states.index(state)] = 1.0
        assert np.array_equal(post[name], onehot)


@settings(max_examples=60)
@given(networks, st.integers(0, 2**31), st.sampled_from([1, 16, 1024]),
       st.floats(0, 0.5), st.floats(0.05, 0.8), st.sampled_from([0.0, 0.3]))
def test_compiled_matches_brute_force(net, ev_seed, merge_limit, p_hard, p_soft, soft_zeros):
    _, model = net
    engine = ExactEngine(model, merge_limit=merge_limit, **FORCED)
    rng = np.random.default_rng(ev_seed)
    for _ in range(3):
        hard, soft = random_evidence(model, rng, p_hard, min(p_soft, 1 - p_hard), soft_zeros)
        _check(engine, model, hard, soft)


def _check_batch(engine: ExactEngine, model: BayesianNetwork, rows: list[Evidence]) -> None:
    """One batch of ``rows`` against brute force row by row; impossible evidence anywhere
    in it must raise, as a single query would."""
    truths = [brute_force(model, dict(r.hard), dict(r.soft)) for r in rows]
    if any(z == 0.0 for _, z in truths):
        with pytest.raises(ImpossibleEvidenceError):
            engine.posteriors_batch(model.batch(rows))
        return
    out = engine.posteriors_batch(model.batch(rows))
    for i, (truth, _) in enumerate(truths):
        for name in model.node_names:
            np.testing.assert_allclose(out[name][i], truth[name], atol=TOL, rtol=0, err_msg=f"row {i} {name}")


@settings(max_examples=40)
@given(networks, st.integers(0, 2**31), st.integers(1, 40))
def test_compiled_batch_matches_brute_force(net, ev_seed, n_rows):
    """Rows of one pattern with different hard states: the batch is grouped by them."""
    _, model = net
    engine = ExactEngine(model, **FORCED)
    rng = np.random.default_rng(ev_seed)
    hard0, soft0 = random_evidence(model, rng, 0.25, 0.5, 0.0)
    if not soft0:
        soft0 = {model.node_names[0]: [1.0] * model.nodes[0].cardinality}
        hard0.pop(model.node_names[0], None)
    rows = []
    for _ in range(n_rows):
        hard = {k: model.node(k).states[int(rng.integers(min(2, model.node(k).cardinality)))] for k in hard0}
        soft = {k: (rng.random(len(v)) + 0.01).tolist() for k, v in soft0.items()}
        rows.append(Evidence(hard=hard, soft=soft))
    _check_batch(engine, model, rows)


def _shipped_networks() -> list[Path]:
    found = []
    for path in sorted(list((ROOT / "scenarios").rglob("*.yaml")) + list((ROOT / "framework" / "bayesarb" / "models").rglob("*.yaml")) + list((ROOT / "tests").rglob("*.yaml"))):
        try:
            load_bayesnet(path)
        except (BayesarbError, OSError, ValueError, TypeError, KeyError):
            continue
        found.append(path)
    return found


SHIPPED = _shipped_networks()


def test_shipped_networks_are_found():
    names = {p.name for p in SHIPPED}
    assert {"paper_bayes.yaml", "sprinkler.yaml", "asia.yaml", "avoid_moving_obstacles.yaml"} <= names


@pytest.mark.parametrize("path", SHIPPED, ids=lambda p: str(p.relative_to(ROOT)))
def test_compiled_equals_junction_tree_on_shipped_networks(path):
    model = load_bayesnet(path)
    compiled, tree = ExactEngine(model), ExactEngine(model, compiled=False)
    if model.temporal is not None:
        # a temporal network's tick is one static query on its slice (virtual nodes
        # included): compare those, the filter's state aside (tests/test_temporal.py)
        compiled.posteriors, tree.posteriors = compiled._static_posteriors, tree._static_posteriors
    rng = np.random.default_rng(len(model))
    roots = [n.name for n in model.nodes if not n.parents]
    others = [n.name for n in model.nodes if n.parents]
    patterns = [([], roots), (others[-1:], roots[1:] or roots), ([], [n.name for n in model.nodes])]
    for hard_nodes, soft_nodes in patterns:
        soft_nodes = [s for s in soft_nodes if s not in hard_nodes]
        rows = []
        for _ in range(12):
            hard = {n: model.node(n).states[int(rng.integers(model.node(n).cardinality))] for n in hard_nodes}
            soft = {n: rng.uniform(0.05, 1.0, model.node(n).cardinality).tolist() for n in soft_nodes}
            rows.append(Evidence(hard=hard, soft=soft))
        for r in rows:
            try:
                want = tree.posteriors(r)
            except ImpossibleEvidenceError:
                with pytest.raises(ImpossibleEvidenceError):
                    compiled.posteriors(r)
                continue
            compiled.posteriors(r)
            got = compiled.posteriors(r)  # the second time: tables built for its hard states
            assert compiled.metadata["path"] == COMPILED
            for name in model.node_names:
                np.testing.assert_allclose(got[name], want[name], atol=TOL, rtol=0, err_msg=name)
        possible = []
        for r in rows:
            try:
                tree.posteriors(r)
                possible.append(r)
            except ImpossibleEvidenceError:
                pass
        if possible and model.temporal is None:  # a temporal network has no batches
            want_b = tree.posteriors_batch(model.batch(possible))
            got_b = compiled.posteriors_batch(model.batch(possible))
            for name in model.node_names:
                np.testing.assert_allclose(got_b[name], want_b[name], atol=TOL, rtol=0, err_msg=name)


def _controller_rows(model, seed, n):
    """The control loop's evidence pattern on the paper network, ``n`` rows: soft on
    distance0..7, distance_of_obstacles and the four direction nodes, hard on
    previous_behavior (cycling through its states)."""
    rng = np.random.default_rng(seed)
    soft_nodes = [f"distance{i}" for i in range(8)] + ["distance_of_obstacles", "left_object", "right_object",
                                                        "front_object", "rear_object"]
    states = model.node("previous_behavior").states
    for t in range(n):
        yield Evidence(hard={"previous_behavior": states[t % len(states)]},
                       soft={k: rng.uniform(0.05, 1, model.node(k).cardinality).tolist() for k in soft_nodes})


def test_the_controller_pattern_is_compiled_and_cached():
    model = load_bayesnet(ROOT / "framework" / "bayesarb" / "models" / "paper_bayes.yaml")
    engine = ExactEngine(model)
    assert engine.metadata["path"] is None
    off = ExactEngine(model, compiled=False)
    for ev in _controller_rows(model, 1, 30):
        got = engine.posteriors(ev)
        # the objects are independent of the rest (their children have no evidence below
        # them) and previous_behavior only selects slices: every query, including the
        # first of each hard state, is compiled
        assert engine.metadata["path"] == COMPILED
        want = off.posteriors(ev)  # the joint table would have 36 million entries
        for name in model.node_names:
            np.testing.assert_allclose(got[name], want[name], atol=TOL, rtol=0)
    assert engine.cached_plans == 1
    plan = engine.plan_for(ev)
    assert plan.info["compiled"]
    info = plan.info["circuit"]
    # the four objects in closed form; distance0..7, position and distance_of_obstacles
    # in the core circuit; left_turn, right_turn and go_ahead read downward
    assert (info["closed_form_roots"], info["core_nodes"], info["downward_nodes"]) == (4, 10, 3)
    assert info["cliques"] >= 1
    assert off.metadata["path"] == JUNCTION_TREE and off.metadata["compiled"] is False


def _root_evidence(model: BayesianNetwork, rng: np.random.Generator) -> tuple[list[str], list[str]]:
    roots = [n.name for n in model.nodes if not n.parents]
    picked = [r for r in roots if rng.random() < 0.8] or roots[:1]
    hard = [r for r in picked[1:] if rng.random() < 0.4]
    return hard, [r for r in picked if r not in hard]


def _root_row(model, rng, hard_nodes, soft_nodes, soft_zeros):
    """One row of root evidence: a random state per hard node, a random likelihood per
    soft node with a share ``soft_zeros`` of its entries zero (never all)."""
    hard = {k: model.node(k).states[int(rng.integers(model.node(k).cardinality))] for k in hard_nodes}
    soft = {}
    for k in soft_nodes:
        v = rng.random(model.node(k).cardinality) + 0.01
        v[rng.random(v.size) < soft_zeros] = 0.0
        if not v.any():
            v[0] = 1.0
        soft[k] = v.tolist()
    return hard, soft


@settings(max_examples=50)
@given(networks, st.integers(0, 2**31), st.integers(1, 30), st.sampled_from([0.0, 0.3]))
def test_factored_path_matches_brute_force(net, ev_seed, n_rows, soft_zeros):
    """Evidence on roots (the control loop's kind): independent roots in closed form, the
    other nodes read downward, hard states mixed within one batch."""
    _, model = net
    engine = ExactEngine(model)
    rng = np.random.default_rng(ev_seed)
    hard_nodes, soft_nodes = _root_evidence(model, rng)
    rows = [Evidence(*_root_row(model, rng, hard_nodes, soft_nodes, soft_zeros)) for _ in range(n_rows)]
    for r in rows[:3]:
        _check(engine, model, dict(r.hard), dict(r.soft))
    _check_batch(engine, model, rows)


def test_factored_path_is_taken_and_refused_where_it_must_be():
    from bayesarb_exact._factored import Factored

    paper = load_bayesnet(ROOT / "framework" / "bayesarb" / "models" / "paper_bayes.yaml")
    engine = ExactEngine(paper)
    roots = [n.name for n in paper.nodes if not n.parents and not n.name.startswith("distance")]
    plan = engine.plan(roots, [f"distance{i}" for i in range(8)])
    assert isinstance(plan.circuit, Factored)
    assert plan.info["circuit"]["core_nodes"] == 0  # every evidence node is an independent root
    # a hard-evidence node with a parent that is not observed: the plain circuit
    plan = engine.plan(["position_of_obstacles"], ["distance0"])
    assert plan.circuit is not None and not isinstance(plan.circuit, Factored)
    # sprinkler, soft evidence on cloudy: sprinkler and rain share cloudy, so wet_grass
    # cannot be read from their marginals
    sprinkler = load_bayesnet(ROOT / "scenarios" / "examples" / "sprinkler.yaml")
    plan = ExactEngine(sprinkler).plan([], ["cloudy"])
    assert plan.circuit is not None and not isinstance(plan.circuit, Factored)
    _check(ExactEngine(sprinkler), sprinkler, {}, {"cloudy": [0.9, 0.3]})


def test_size_limit_and_hard_only_patterns_use_the_junction_tree():
    model = load_bayesnet(ROOT / "framework" / "bayesarb" / "models" / "paper_bayes.yaml")
    small = ExactEngine(model, circuit_limit=10)
    ev = Evidence(soft={f"distance{i}": [0.3, 0.7] for i in range(8)})
    want = ExactEngine(model).posteriors(ev)
    got = small.posteriors(ev)
    assert small.metadata["path"] == JUNCTION_TREE
    assert "more than 10 table entries" in small.plan_for(ev).info["circuit"]["refused"]
    for name in model.node_names:
        np.testing.assert_allclose(got[name], want[name], atol=TOL, rtol=0)
    engine = ExactEngine(model)
    engine.posteriors(Evidence(hard={"previous_behavior": "none"}))
    assert engine.metadata["path"] == JUNCTION_TREE  # no soft evidence: nothing to compile


def test_underflow_and_impossible_evidence_go_to_the_junction_tree():
    model = _fan_network(40, 2e-12, 1e-12)  # P(evidence) ~ 1e-469
    engine = ExactEngine(model)
    ev = Evidence(soft={f"c{i}": [1.0, 0.0] for i in range(40)})
    post = engine.posteriors(ev)
    assert engine.metadata["path"] == JUNCTION_TREE
    ratio = 2.0**40
    np.testing.assert_allclose(post["cause"], [ratio / (ratio + 1), 1 / (ratio + 1)], rtol=1e-12)
    out = engine.posteriors_batch(model.batch([ev, ev]))
    np.testing.assert_allclose(out["cause"][1], post["cause"], rtol=1e-12)

    model = _fan_network(3, 1.0, 0.0)  # c_i = seen  <=>  cause = a
    engine = ExactEngine(model)
    ok = Evidence(hard={"c0": "seen"}, soft={"c1": [0.5, 1.0]})
    engine.posteriors(ok)
    engine.posteriors(ok)
    assert engine.metadata["path"] == COMPILED
    with pytest.raises(ImpossibleEvidenceError, match=r"evidence c0=seen, c1~\[0.0, 1.0\] has probability zero"):
        engine.posteriors(Evidence(hard={"c0": "seen"}, soft={"c1": [0.0, 1.0]}))
    rows = [Evidence(hard={"c0": s}, soft={"c1": [0.0, 1.0]}) for s in ("unseen", "seen", "unseen", "seen")]
    with pytest.raises(ImpossibleEvidenceError, match=r"2 of 4 row\(s\): 1, 3") as info:
        engine.posteriors_batch(model.batch(rows))
    assert info.value.rows == [1, 3]


def test_sprinkler_worked_example():
    """The numbers of docs/engines.md: soft evidence λ = (0.8, 0.2) on wet_grass."""
    model = load_bayesnet(ROOT / "scenarios" / "examples" / "sprinkler.yaml")
    engine = ExactEngine(model)
    ev = Evidence(soft={"wet_grass": [0.8, 0.2]})
    post = engine.posteriors(ev)
    assert engine.metadata["path"] == COMPILED
    # hand-computed: P(w=t) = 0.6471, so f = 0.8 * 0.6471 + 0.2 * 0.3529 = 0.58826
    # P(r=t, w=t) = 0.4581 and P(r=t, w=f) = 0.0419: P(r=t, e) = 0.8 * 0.4581 + 0.2 * 0.0419
    f = 0.8 * 0.6471 + 0.2 * 0.3529
    np.testing.assert_allclose(post["wet_grass"], [0.8 * 0.6471 / f, 0.2 * 0.3529 / f], atol=1e-12)
    np.testing.assert_allclose(post["rain"][0], (0.8 * 0.4581 + 0.2 * 0.0419) / f, atol=1e-12)
    hard = engine.posteriors(Evidence(hard={"wet_grass": "true"}, soft={"cloudy": [1.0, 1.0]}))
    np.testing.assert_allclose(hard["rain"][0], 0.4581 / 0.6471, atol=1e-12)  # the known 0.7079
    np.testing.assert_allclose(hard["sprinkler"][0], 0.2781 / 0.6471, atol=1e-12)  # the known 0.4298


def test_batch_with_many_hard_state_tuples_is_one_compiled_pass():
    """Hard evidence enters a batch as one-hot λ columns: 40 rows with about 40 distinct
    tuples of hard states are one pass of the batch plan, each row equal to brute force."""
    doc = {"nodes": [{"name": f"h{i}", "states": ["a", "b", "c"], "cpt": [0.2, 0.3, 0.5]} for i in range(4)]
           + [{"name": "x", "states": ["u", "v"], "parents": ["h0", "h1", "h2", "h3"],
               "cpt": np.random.default_rng(1).dirichlet([1, 1], size=(3, 3, 3, 3)).tolist()}]}
    model = bayesnet_from_dict(doc)
    engine = ExactEngine(model)
    rng = np.random.default_rng(0)
    n = 40
    batch = EvidenceBatch({f"h{i}": rng.integers(0, 3, n) for i in range(4)}, {"x": rng.random((n, 2)) + 0.1}, n)
    out = engine.posteriors_batch(batch)
    assert engine.metadata["path"] == COMPILED
    assert len({tuple(batch.hard[f"h{j}"][i] for j in range(4)) for i in range(n)}) > 30
    for i in range(n):
        hard = {f"h{j}": "abc"[int(batch.hard[f"h{j}"][i])] for j in range(4)}
        truth, _ = brute_force(model, hard, {"x": batch.soft["x"][i]})
        for name in model.node_names:
            np.testing.assert_allclose(out[name][i], truth[name], atol=TOL, rtol=0, err_msg=f"row {i} {name}")
        for j in range(4):  # exactly one-hot
            assert np.array_equal(out[f"h{j}"][i], np.eye(3)[batch.hard[f"h{j}"][i]])


@pytest.mark.parametrize("options, message", [
    ({"compiled": "maybe"}, "option 'compiled' of engine 'exact' must be true or false, got 'maybe'"),
    ({"circuit_limit": "abc"}, "option 'circuit_limit' .* positive whole number, got 'abc'"),
    ({"circuit_limit": 0}, "positive whole number, got 0"),
    ({"merge_limit": True}, "option 'merge_limit'"),
])
def test_bad_options_are_reported(options, message):
    model = load_bayesnet(ROOT / "scenarios" / "examples" / "sprinkler.yaml")
    with pytest.raises(InputError, match=message):
        ExactEngine(model, **options)


def _two_roots_and_a_child() -> BayesianNetwork:
    rng = np.random.default_rng(3)
    return bayesnet_from_dict({"name": "vee", "nodes": [
        {"name": "h", "states": ["a", "b", "c"], "cpt": [0.2, 0.3, 0.5]},
        {"name": "r", "states": ["u", "v"], "cpt": [0.6, 0.4]},
        {"name": "x", "states": ["p", "q", "s"], "parents": ["h", "r"], "cpt": rng.dirichlet([1, 1, 1], (3, 2)).tolist()},
        {"name": "y", "states": ["p", "q"], "parents": ["x"], "cpt": rng.dirichlet([1, 1], 3).tolist()},
    ]})


@pytest.mark.parametrize("network, hard, soft, kind", [
    ("vee", ["h"], ["r"], "factored, hard slices"),  # a hard root: each row selects its CPT slices
    ("sprinkler", ["wet_grass"], ["cloudy"], "factored, hard as λ"),  # a hard node with parents
    ("sprinkler", ["sprinkler"], ["cloudy"], "circuit, hard as λ"),  # wet_grass's parents share cloudy
])
def test_batch_plans_of_each_kind_match_brute_force(network, hard, soft, kind):
    """Every kind of batch plan, rows with mixed hard states in one pass, row by row
    against brute force; hard-evidence nodes come out exactly one-hot."""
    from bayesarb_exact._circuit import Circuit
    from bayesarb_exact._factored import Factored

    model = _two_roots_and_a_child() if network == "vee" else load_bayesnet(ROOT / "scenarios" / "examples" / f"{network}.yaml")
    engine = ExactEngine(model)
    rng = np.random.default_rng(7)
    rows = [Evidence(hard={h: model.node(h).states[int(rng.integers(model.node(h).cardinality))] for h in hard},
                     soft={s: (rng.random(model.node(s).cardinality) + 0.05).tolist() for s in soft})
            for _ in range(600)]  # more than one chunk of CIRCUIT_CHUNK rows
    rows = [r for r in rows if brute_force(model, dict(r.hard), dict(r.soft))[1] > 0]
    batch = model.batch(rows)
    out = engine.posteriors_batch(batch)
    assert engine.metadata["path"] == COMPILED
    unsigned = EvidenceBatch({k: v.astype(np.uint64) for k, v in batch.hard.items()}, batch.soft, batch.size)
    for name, got in engine.posteriors_batch(unsigned).items():  # any integer dtype for the states
        np.testing.assert_array_equal(got, out[name])
    plan = engine.plan_for(rows[0]).batch_circuit()
    if kind == "factored, hard slices":
        assert isinstance(plan, Factored) and plan.hard_terms
    elif kind == "factored, hard as λ":
        assert isinstance(plan, Factored) and not plan.hard_terms
    else:
        assert isinstance(plan, Circuit) and plan.hard == ()
    for i in range(0, len(rows), 37):
        truth, _ = brute_force(model, dict(rows[i].hard), dict(rows[i].soft))
        for name in model.node_names:
            np.testing.assert_allclose(out[name][i], truth[name], atol=TOL, rtol=0, err_msg=f"row {i} {name}")
        for h in hard:
            assert np.array_equal(out[h][i], np.eye(model.node(h).cardinality)[model.node(h).states.index(rows[i].hard[h])])


def test_one_clique_circuit_reads_without_the_kronecker_product():
    """A single query on a one-clique circuit takes the (M @ B) @ A reading; equal to brute force."""
    model = load_bayesnet(ROOT / "scenarios" / "examples" / "sprinkler.yaml")
    engine = ExactEngine(model)
    rng = np.random.default_rng(2)
    for _ in range(5):
        soft = {n: (rng.random(2) + 0.01).tolist() for n in ("cloudy", "sprinkler", "rain", "wet_grass")}
        _check(engine, model, {}, soft)
    circ = engine.plan_for(Evidence(soft=soft)).circuit
    core = getattr(circ, "core", circ)  # the factored plan's core circuit, or the circuit
    assert core is not None and core.lone is not None and len(core.cliques) == 1


@pytest.mark.parametrize("hard, soft, message", [
    ({"rain": np.array([0.0, 1.0, 0.0])}, None, r"hard evidence on 'rain' must be an integer array of shape \(3,\)"),
    ({"rain": np.array([0, 1, 2])}, None, r"hard evidence on 'rain': state index out of range 0..1 in row\(s\) 2"),
    ({"rain": np.array([0, -1, 1])}, None, r"out of range 0..1 in row\(s\) 1"),
    (None, np.ones((3, 3)), r"soft evidence on 'cloudy' has shape \(3, 3\), expected \(3, 2\)"),
    (None, [[1, 0], [-1, 1], [1, 1]], r"'cloudy' must be finite and non-negative: row\(s\) 1"),
    (None, [[1, 0], [1, 1], [np.nan, 1]], r"'cloudy' must be finite and non-negative: row\(s\) 2"),
    (None, [[np.inf, 0], [1, 1], [1, 1]], r"'cloudy' must be finite and non-negative: row\(s\) 0"),
    (None, [[1, 0], [0, 0], [1, 1]], r"'cloudy' is all zero \(no state possible\) in row\(s\) 1"),
])
def test_bad_batches_name_the_node_and_rows(hard, soft, message):
    """The batch's λ is checked for all nodes at once; a failure names the node and rows."""
    from bayesarb.errors import EvidenceError

    model = load_bayesnet(ROOT / "scenarios" / "examples" / "sprinkler.yaml")
    batch = EvidenceBatch(hard if hard is not None else {"rain": np.array([0, 1, 0])},
                          {"cloudy": np.asarray(soft if soft is not None else np.ones((3, 2)), dtype=float),
                           "wet_grass": np.ones((3, 2))}, 3)
    for engine in (ExactEngine(model), ExactEngine(model, compiled=False)):
        with pytest.raises(EvidenceError, match=message):
            engine.posteriors_batch(batch)


@pytest.mark.parametrize("vec, message", [
    ({0.2, 0.8}, "is not a list of numbers"),  # unordered: refused, not read in some order
    (np.array([[0.2], [0.8]]), r"must be one list of 2 numbers, got nested lists of shape \[2, 1\]"),
    ([[0.2], [0.8]], r"must be one list of 2 numbers, got nested lists of shape \[2, 1\]"),
    ([0.2, "x"], "is not a list of numbers"),
    ([0.2], "has 1 values"),
    ([1.0, np.nan], "must be finite and non-negative"),
    ([np.inf, 1.0], "must be finite and non-negative"),
    ([-1.0, 2.0], "must be finite and non-negative"),
    ([0.0, 0.0], "is all zero"),
])
def test_bad_soft_vectors_of_one_query_are_refused(vec, message):
    """One query's likelihoods are checked as one array; each bad kind is refused with
    the node named, and good ones of any ordered kind give the same answer."""
    from bayesarb.errors import EvidenceError

    model = load_bayesnet(ROOT / "scenarios" / "examples" / "sprinkler.yaml")
    engine = ExactEngine(model)
    with pytest.raises(EvidenceError, match=f"soft evidence on 'cloudy' {message}"):
        engine.posteriors(Evidence(soft={"cloudy": vec, "rain": [0.5, 0.5]}))
    want = engine.posteriors(Evidence(soft={"cloudy": [0.2, 0.8], "rain": [0.5, 0.5]}))
    for good in ((0.2, 0.8), np.array([0.2, 0.8]), [2, 8]):
        got = engine.posteriors(Evidence(soft={"cloudy": good, "rain": [0.5, 0.5]}))
        for name in model.node_names:
            np.testing.assert_allclose(got[name], want[name], atol=TOL, rtol=0)


def test_paper_network_with_observed_roots_matches_the_junction_tree():
    """Soft evidence on distance0..7, hard on every other root: position_of_obstacles (eight
    parents) is read from the Kronecker products of two halves of them, the effect nodes
    as one level; single queries and a batch equal the junction tree's."""
    model = load_bayesnet(ROOT / "framework" / "bayesarb" / "models" / "paper_bayes.yaml")
    engine, tree = ExactEngine(model), ExactEngine(model, compiled=False)
    dist = [f"distance{i}" for i in range(8)]
    roots = [n.name for n in model.nodes if not n.parents and n.name not in dist]
    rng = np.random.default_rng(5)
    rows = [Evidence(hard={r: model.node(r).states[int(rng.integers(model.node(r).cardinality))] for r in roots},
                     soft={d: rng.uniform(0.05, 1, 2).tolist() for d in dist}) for _ in range(40)]
    for ev in rows:
        got, want = engine.posteriors(ev), tree.posteriors(ev)
        assert engine.metadata["path"] == COMPILED
        for name in model.node_names:
            np.testing.assert_allclose(got[name], want[name], atol=TOL, rtol=0, err_msg=name)
    assert any(lv.halves is not None for lv in engine.plan_for(rows[0]).circuit.levels)
    got_b, want_b = engine.posteriors_batch(model.batch(rows)), tree.posteriors_batch(model.batch(rows))
    assert engine.metadata["path"] == COMPILED
    for name in model.node_names:
        np.testing.assert_allclose(got_b[name], want_b[name], atol=TOL, rtol=0, err_msg=name)


def test_batch_plan_with_tables_per_hard_tuple_when_indicators_are_too_large():
    """When hard evidence as one-hot λ would exceed circuit_limit, the batch plan binds
    its tables per tuple of hard states and runs one pass per tuple; too many tuples for
    the rows go to the junction tree. Both equal brute force."""
    from bayesarb_exact._circuit import Circuit

    model = load_bayesnet(ROOT / "scenarios" / "examples" / "sprinkler.yaml")
    engine = ExactEngine(model, circuit_limit=40)
    rng = np.random.default_rng(4)
    n = 200
    batch = EvidenceBatch({"sprinkler": rng.integers(0, 2, n), "rain": rng.integers(0, 2, n)},
                          {"cloudy": rng.random((n, 2)) + 0.05}, n)
    out = engine.posteriors_batch(batch)
    plan = engine.plan_for(batch).batch_circuit()
    assert isinstance(plan, Circuit) and plan.hard and engine.metadata["path"] == COMPILED
    few = EvidenceBatch({k: v[:20] for k, v in batch.hard.items()}, {"cloudy": batch.soft["cloudy"][:20]}, 20)
    out_few = engine.posteriors_batch(few)  # four tuples in 20 rows: more than 1 + 20 // 16
    assert engine.metadata["path"] == JUNCTION_TREE
    for got, m in ((out, n), (out_few, 20)):
        for i in range(0, m, 7):
            hard = {k: model.node(k).states[int(batch.hard[k][i])] for k in ("sprinkler", "rain")}
            truth, _ = brute_force(model, hard, {"cloudy": batch.soft["cloudy"][i]})
            for name in model.node_names:
                np.testing.assert_allclose(got[name][i], truth[name], atol=TOL, rtol=0, err_msg=f"row {i} {name}")


def _check_marginals(engine: ExactEngine, model: BayesianNetwork, hard: dict, soft: dict, nodes: tuple) -> None:
    """``marginals(ev, nodes)``: those nodes only, equal to brute force, the first query
    of a tuple of hard states (junction tree) and the next (the narrowed plan) alike."""
    truth, z = brute_force(model, hard, soft)
    ev = Evidence(hard=hard, soft=soft)
    if z == 0.0:
        with pytest.raises(ImpossibleEvidenceError, match="probability zero"):
            engine.marginals(ev, nodes)
        return
    for _ in range(2):
        got = engine.marginals(ev, nodes)
        assert list(got) == [n for n in model.node_names if n in nodes]
        for name in nodes:
            np.testing.assert_allclose(got[name], truth[name], atol=TOL, rtol=0, err_msg=name)
    if soft and z > 1e-200:
        assert engine.metadata["path"] == COMPILED


@settings(max_examples=60)
@given(networks, st.integers(0, 2**31), st.floats(0, 0.5), st.floats(0.05, 0.8), st.sampled_from([0.0, 0.3]))
def test_marginals_of_some_nodes_match_brute_force(net, ev_seed, p_hard, p_soft, soft_zeros):
    """A plan narrowed to a few nodes (the control loop's β reads four) computes what they
    need and gives the same marginals as enumerating the joint table."""
    _, model = net
    engine = ExactEngine(model, **FORCED)
    rng = np.random.default_rng(ev_seed)
    for _ in range(3):
        hard, soft = random_evidence(model, rng, p_hard, min(p_soft, 1 - p_hard), soft_zeros)
        k = int(rng.integers(1, len(model) + 1))
        nodes = tuple(str(n) for n in rng.choice(model.node_names, k, replace=False))
        _check_marginals(engine, model, hard, soft, nodes)


@settings(max_examples=40)
@given(networks, st.integers(0, 2**31), st.sampled_from([0.0, 0.3]))
def test_marginals_on_the_factored_path_match_brute_force(net, ev_seed, soft_zeros):
    """Evidence on roots: the narrowed factored plan reads downward only the barren nodes
    asked for and those they hang from."""
    _, model = net
    engine = ExactEngine(model)
    rng = np.random.default_rng(ev_seed)
    hard_nodes, soft_nodes = _root_evidence(model, rng)
    for _ in range(3):
        hard, soft = _root_row(model, rng, hard_nodes, soft_nodes, soft_zeros)
        parents = {p for n in model.nodes for p in n.parents}
        pick = [n for n in model.node_names if n not in parents]  # leaves: the barren nodes' end
        nodes = tuple(str(n) for n in rng.choice(pick, int(rng.integers(1, len(pick) + 1)), replace=False))
        _check_marginals(engine, model, hard, soft, nodes)


def test_the_controller_pattern_narrowed_to_what_beta_reads():
    """The paper network's control-loop pattern, asked for β's four nodes: the same
    values as every posterior, bit for bit, from a plan with smaller tables (the core
    circuit leaves distance0..7 out)."""
    from bayesarb.bias import bias_nodes

    model = load_bayesnet(ROOT / "framework" / "bayesarb" / "models" / "paper_bayes.yaml")
    engine = ExactEngine(model)
    reads = bias_nodes(model)
    assert reads == ("distance_of_obstacles", "left_turn", "right_turn", "go_ahead")
    for ev in _controller_rows(model, 3, 20):
        got, full = engine.marginals(ev, reads), engine.posteriors(ev)
        assert engine.metadata["path"] == COMPILED
        assert list(got) == list(reads)
        for name in reads:
            assert np.array_equal(got[name], full[name]), name
    plan = engine.plan_for(ev)
    narrowed = plan._reads(reads)[0]
    assert narrowed.info["table_entries"] < plan.circuit.info["table_entries"]
    assert engine.cached_plans == 1


def test_marginals_name_an_unknown_node_and_default_to_narrowed_posteriors():
    from bayesarb.errors import UnknownNameError
    from bayesarb.interfaces import InferenceEngine

    model = load_bayesnet(ROOT / "scenarios" / "examples" / "sprinkler.yaml")
    engine = ExactEngine(model)
    ev = Evidence(soft={"cloudy": [0.9, 0.3]})
    with pytest.raises(UnknownNameError, match="wet_gras"):
        engine.marginals(ev, ("wet_gras",))

    class Plain(InferenceEngine):  # an engine with posteriors() only
        name = "plain"

        def posteriors(self, evidence=None):
            return engine.posteriors(evidence)

    plain = Plain(model)
    got = plain.marginals(ev, ["rain", "cloudy"])
    assert list(got) == ["rain", "cloudy"]
    for name in got:
        assert np.array_equal(got[name], engine.posteriors(ev)[name])
    with pytest.raises(UnknownNameError, match="wet_gras"):
        plain.marginals(ev, ["wet_gras"])
