"""Hand-computed activations of a three-module network (DESIGN §4), worked out below
with the formulas, not copied from the code's output; the ``maes`` plugin and the
plain-loop reference must both give them.

Network (``bayesarb.testing.behaviornet.three_module_network``): parameters φ=10, γ=20,
δ=10, π=10, θ=25; goal g (strength 1); protected goal p.
    a: preconditions [p]   add [q]   delete []
    b: preconditions [q]   add [g]   delete []
    c: preconditions [p]   add [g]   delete [p]
State S = {p} at every tick, so a and c are executable, b is not.

Counts: #M(p)=2 (a, c), #M(q)=1 (b); #A(q)=1 (a), #A(g)=2 (b, c); #U(p)=1 (c); every
module has one precondition, one add entry; #d_c = 1.
Links: predecessor b→a (q), successor a→b (q), conflictor a→c (p); c→c is no link.

Constant inputs per tick:
    state:     a = φ·1/#M(p)·1/#c_a = 10·½ = 5;   c = 5;   b = 0 (q false)
    goals:     b = γ·1·1/#A(g)·1/#a_b = 20·½ = 10; c = 10; a = 0
    protected: c = δ·1/#U(p)·1/#d_c = 10
"""

from __future__ import annotations

import pytest

from bayesarb.behaviornet import behavior_network_from_dict
from bayesarb.testing.behaviornet import three_module_network
from bayesarb_maes import make_maes, make_min_cho
from bayesarb_maes.reference import ReferenceMaes

@pytest.fixture(params=["plugin", "reference"])
def maes(request):
    spec = three_module_network()
    return make_maes(spec) if request.param == "plugin" else ReferenceMaes(spec)


def _act(rec):
    return rec["activation"] if isinstance(rec, dict) else rec.activation


def _get(rec, key):
    return rec[key] if isinstance(rec, dict) else getattr(rec, key)


def test_three_ticks_by_hand(maes):
    S = {"p"}
    # tick 1, α(0) = 0: no spreading. sums a=5, b=10, c=5+10-10=5; total 20;
    # decay factor 3·10/20 = 1.5 → 7.5, 15, 7.5. Nothing ≥ θ=25: θ → 22.5.
    r1 = maes.step(S)
    assert _act(r1) == pytest.approx({"a": 7.5, "b": 15.0, "c": 7.5})
    assert _get(r1, "selected") is None and _get(r1, "theta") == pytest.approx(25.0)

    # tick 2 from (7.5, 15, 7.5):
    #   backward b→a: α_b·1/#A(q)·1/#a_a = 15
    #   forward a→b: α_a·(φ/γ)·1/#M(q)·1/#c_b = 7.5·0.5 = 3.75
    #   conflictor a takes from c: min(α_c=7.5, α_a·(δ/γ)·1/#U(p)·1/#d_c = 3.75) = 3.75
    #   sums a = 7.5+5+15 = 27.5, b = 15+10+3.75 = 28.75, c = 7.5+5+10-10-3.75 = 8.75
    #   total 65, factor 30/65 = 6/13
    r2 = maes.step(S)
    assert _act(r2) == pytest.approx({"a": 27.5 * 6 / 13, "b": 28.75 * 6 / 13, "c": 8.75 * 6 / 13})
    assert _get(r2, "selected") is None and _get(r2, "theta") == pytest.approx(22.5)

    # tick 3 from (165/13, 172.5/13, 52.5/13):
    #   backward to a: 172.5/13; forward to b: 0.5·165/13 = 82.5/13
    #   conflictor: min(52.5/13, 82.5/13) = 52.5/13 (all of c's activation)
    #   sums a = 165/13 + 5 + 172.5/13 = 402.5/13, b = 172.5/13 + 10 + 82.5/13 = 385/13,
    #        c = 52.5/13 + 5 + 10 - 10 - 52.5/13 = 5 = 65/13; total 852.5/13
    #   factor 30·13/852.5 → a = 402.5·30/852.5, b = 385·30/852.5, c = 65·30/852.5
    #   β_a = 10 is added after the decay: α_a = 14.164... + 10 = 24.164 ≥ θ = 20.25 → a wins.
    r3 = maes.step(S, {"a": 10.0})
    total = 852.5
    assert _act(r3) == pytest.approx({"a": 402.5 * 30 / total + 10.0, "b": 385 * 30 / total, "c": 65 * 30 / total})
    assert _get(r3, "theta") == pytest.approx(20.25)
    assert _get(r3, "selected") == "a"


def test_components_and_reset_after_selection():
    spec = three_module_network()
    net = make_maes(spec)
    net.step({"p"})
    r2 = net.step({"p"})
    ca, cb, cc = (r2.components[m] for m in "abc")
    assert (ca["state"], ca["goals"], ca["protected"], ca["backward"], ca["forward"], ca["conflictor"]) \
        == pytest.approx((5, 0, 0, 15, 0, 0))
    assert (cb["state"], cb["goals"], cb["backward"], cb["forward"]) == pytest.approx((0, 10, 0, 3.75))
    assert (cc["state"], cc["goals"], cc["protected"], cc["conflictor"]) == pytest.approx((5, 10, 10, 3.75))
    assert ca["sum"] == pytest.approx(27.5) and ca["decay_factor"] == pytest.approx(6 / 13)
    r3 = net.step({"p"}, {"a": 10.0})
    assert r3.components["a"]["bias"] == 10.0
    assert r3.components["a"]["carried"] == 0.0  # the winner returns to 0 ...
    assert r3.components["b"]["carried"] == pytest.approx(r3.activation["b"])
    r4 = net.step({"p"})
    assert r4.components["a"]["previous"] == 0.0  # ... and the next tick spreads from there
    assert r4.theta == pytest.approx(25.0)  # θ back to its initial value after a selection
    # β stays in the carried activation (docs/behavior-network.md): a bias too small to win
    # is part of the activation the next tick spreads from
    net.reset()
    r = net.step({"p"}, {"c": 1.0})
    assert r.activation["c"] == pytest.approx(7.5 + 1.0)
    assert net.step({"p"}).components["c"]["previous"] == pytest.approx(8.5)


def test_min_cho_by_hand():
    # Equation 3 with indicators, S = {p}:
    #   S term: φ·#true preconditions → a 10, b 0, c 10
    #   G term: γ·Σ goal strengths in the add list → a 0, b 20, c 20
    #   P term: δ·#protected goals in the delete list → c 10
    #   SP_EW: predecessor b→a active (q false) → a + γ = 20
    #   SP_FW: successor a→b active (q false, a executable) → b + φ = 10
    #   SP_PG: conflictor a→c active (p true) → c − δ = 10
    # D = a 30, b 30, c 10 → a and c executable, a ≥ θ = 25: a wins; θ stays 25.
    spec = three_module_network()
    net = make_min_cho(spec)
    for _ in range(2):  # nothing carries over between ticks
        r = net.step({"p"})
        assert r.activation == pytest.approx({"a": 30, "b": 30, "c": 10})
        assert r.selected == "a" and r.theta == 25.0
    r = net.step({"p"}, {"c": 25.0})  # β is added to D: c = 35 beats a = 30
    assert r.selected == "c" and r.activation["c"] == pytest.approx(35.0)


# Mutual conflict at equal activation (a regression: float noise, 1.4999999999999998 vs
# 1.5, used to decide which of the two inhibits).
#   m0: preconditions [p0, p1, p2], delete [p0];  m1: nothing;  m2: preconditions [p0], delete [p0]
# No goals, no protected goals, no add lists, so no predecessor or successor links; the
# conflictor links are m0→m2 and m2→m0 over p0 (mutual whenever p0 is true).
# Counts: #M(p0)=2 (m0, m2), #M(p1)=#M(p2)=1; #U(p0)=2 (m0, m2); #c_m0=3, #c_m2=1; #d=1.
MUTUAL = {
    "name": "mutual",
    "parameters": {"phi": 25, "gamma": 1, "delta": 1, "pi": 1, "theta": 2, "xi": 0},
    "modules": [
        {"name": "m0", "behavior": "b0", "preconditions": ["p0", "p1", "p2"], "delete": ["p0"]},
        {"name": "m1", "behavior": "b1"},
        {"name": "m2", "behavior": "b2", "preconditions": ["p0"], "delete": ["p0"]},
    ],
}


@pytest.fixture(params=["plugin", "reference"])
def mutual_kind(request):
    def build(**params):
        doc = {**MUTUAL, "parameters": {**MUTUAL["parameters"], **params}}
        spec = behavior_network_from_dict(doc, behaviors=["b0", "b1", "b2"])
        return make_maes(spec) if request.param == "plugin" else ReferenceMaes(spec)
    return build


def test_mutual_conflictors_with_equal_activation_both_take(mutual_kind):
    maes = mutual_kind()
    # tick 1, S = {p0, p1}, α(0) = 0: state m0 = 25·(½·⅓ + 1·⅓) = 12.5, m2 = 25·½ = 12.5,
    # m1 = 0; the conflictors take min(0, ...) = 0. Mass 25, factor nπ/25 = 3/25 → 1.5, 0, 1.5.
    # Executable: m1 (0) and m2 (1.5), both < θ = 2: nothing selected, θ → 1.8.
    r1 = maes.step({"p0", "p1"})
    assert _act(r1) == pytest.approx({"m0": 1.5, "m1": 0.0, "m2": 1.5})
    assert _get(r1, "selected") is None and _get(r1, "theta") == pytest.approx(2.0)
    # tick 2, S = {p0}: state m0 = 25·½·⅓ = 25/6, m2 = 12.5. α_m0 = α_m2 = 1.5: a mutual
    # conflict at equal activation, so BOTH take (docs/behavior-network.md):
    #   m0 takes from m2: min(1.5, 1.5·(δ/γ)·1/#U(p0)·1/#d_m2) = min(1.5, 0.75) = 0.75, and
    #   m2 takes 0.75 from m0 likewise.
    # sums m0 = 1.5 + 25/6 − 0.75 = 59/12, m2 = 1.5 + 12.5 − 0.75 = 13.25, m1 = 0; mass 109/6,
    # factor 3·6/109 = 18/109 → m0 = 88.5/109 = 0.81193, m2 = 238.5/109 = 2.18807.
    # (If only m2 took, m0 = 4.91667 and m2 = 14: 0.77974 and 2.22026.)
    # m2 is executable and 2.18807 ≥ θ = 1.8: m2 is selected.
    r2 = maes.step({"p0"})
    assert _act(r2) == pytest.approx({"m0": 88.5 / 109, "m1": 0.0, "m2": 238.5 / 109}, rel=1e-12)
    assert _get(r2, "selected") == "m2" and _get(r2, "theta") == pytest.approx(1.8)


def test_mutual_conflict_tie_decides_the_selection(mutual_kind):
    maes = mutual_kind(delta=2, pi=10, theta=26)
    # tick 1: sums 12.5, 0, 12.5, factor 30/25 = 1.2 → 15, 0, 15; θ = 26 not reached → θ 23.4.
    assert _act(maes.step({"p0", "p1"})) == pytest.approx({"m0": 15.0, "m1": 0.0, "m2": 15.0})
    # tick 2: each takes min(15, 15·(δ/γ = 2)·½·1) = 15 from the other:
    #   m0 = 15 + 25/6 − 15 = 25/6, m2 = 15 + 12.5 − 15 = 12.5; mass 50/3, factor 1.8
    #   → m0 = 7.5, m2 = 22.5 < θ = 23.4: nothing selected. (Had m0 not taken: m2 = 27.5
    #   → 26.05 ≥ 23.4, selected.)
    r2 = maes.step({"p0"})
    assert _act(r2) == pytest.approx({"m0": 7.5, "m1": 0.0, "m2": 22.5}, rel=1e-12)
    assert _get(r2, "selected") is None and _get(r2, "theta") == pytest.approx(23.4)
