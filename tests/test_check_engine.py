"""``check_engine``: its brute-force reference, that it catches broken engines, and a run
over every installed engine."""

from __future__ import annotations

import functools

import numpy as np
import pytest

from bayesarb.bayesnet import BayesianNetwork, Evidence, bayesnet_from_dict
from bayesarb.errors import ImpossibleEvidenceError
from bayesarb.interfaces import InferenceEngine
from bayesarb.plugins import get_host
from bayesarb.testing import check_engine
from bayesarb.testing.engine import (
    EngineReport,
    brute_force_posteriors,
    random_loopy_network,
    random_polytree,
)

SPRINKLER = bayesnet_from_dict({
    "name": "sprinkler",
    "nodes": [
        {"name": "rain", "states": ["yes", "no"], "cpt": [0.2, 0.8]},
        {"name": "sprinkler", "states": ["on", "off"], "cpt": [0.4, 0.6]},
        {"name": "wet", "states": ["yes", "no"], "parents": ["sprinkler", "rain"],
         "cpt": [[[0.99, 0.01], [0.9, 0.1]], [[0.8, 0.2], [0.0, 1.0]]]},
    ],
})


def test_brute_force_against_hand_computed_numbers():
    # P(wet=yes) = .4*.2*.99 + .4*.8*.9 + .6*.2*.8 + 0 = .0792 + .288 + .096 = .4632
    prior = brute_force_posteriors(SPRINKLER)
    assert prior["wet"][0] == pytest.approx(0.4632, abs=1e-12)
    # P(rain=yes | wet=yes) = (.4*.2*.99 + .6*.2*.8) / .4632 = .1752 / .4632
    post = brute_force_posteriors(SPRINKLER, Evidence(hard={"wet": "yes"}))
    assert post["rain"][0] == pytest.approx(0.1752 / 0.4632, abs=1e-12)
    assert post["wet"].tolist() == [1.0, 0.0]
    # Soft evidence [0.5, 1] on rain: P(rain=yes) = .2*.5 / (.1 + .8)
    soft = brute_force_posteriors(SPRINKLER, Evidence(soft={"rain": [0.5, 1.0]}))
    assert soft["rain"][0] == pytest.approx(0.1 / 0.9, abs=1e-12)
    with pytest.raises(ImpossibleEvidenceError):
        brute_force_posteriors(SPRINKLER, Evidence(hard={"wet": "yes", "sprinkler": "off", "rain": "no"}))


def test_random_generators_make_what_they_say():
    import networkx as nx

    rng = np.random.default_rng(0)
    for _ in range(5):
        tree = random_polytree(rng, 9)
        assert nx.is_forest(tree.graph.to_undirected()) and len(tree) == 9
        loopy = random_loopy_network(rng, 6)
        assert not nx.is_forest(loopy.graph.to_undirected())


class BruteForceEngine(InferenceEngine):
    """A correct (slow) engine: check_engine must pass it."""

    name = "brute"
    exact = True

    def posteriors(self, evidence=None):
        return brute_force_posteriors(self.model, evidence)


def test_a_correct_engine_passes_and_gets_a_report():
    report = check_engine(BruteForceEngine, seed=3)
    assert isinstance(report, EngineReport)
    assert report.max_error_polytree == 0.0 and report.max_error_loopy == 0.0
    assert report.networks == 5 and "batch equals row by row" in report.checks
    assert "brute-force" in report.reference


class IgnoresSoftEvidence(BruteForceEngine):
    def posteriors(self, evidence=None):
        hard = dict(evidence.hard) if evidence else {}
        return brute_force_posteriors(self.model, Evidence(hard=hard))


class ForgetsOneHot(BruteForceEngine):
    def posteriors(self, evidence=None):
        out = brute_force_posteriors(self.model, evidence)
        for name in (evidence.hard if evidence else {}):
            k = len(out[name])
            out[name] = np.full(k, 1.0 / k)
        return out


class DropsANode(BruteForceEngine):
    def posteriors(self, evidence=None):
        out = brute_force_posteriors(self.model, evidence)
        out.pop(self.model.node_names[-1])
        return out


class BadBatch(BruteForceEngine):
    def posteriors_batch(self, batch):
        out = super().posteriors_batch(batch)
        return {k: v[::-1] for k, v in out.items()}


class SwallowsImpossible(BruteForceEngine):
    def posteriors(self, evidence=None):
        try:
            return brute_force_posteriors(self.model, evidence)
        except ImpossibleEvidenceError:
            return {n.name: np.full(n.cardinality, 1.0 / n.cardinality) for n in self.model.nodes}


class LoopyPretendingExact(BruteForceEngine):
    """Exact on polytrees only, yet claims exact=True: must fail on loopy networks."""

    def posteriors(self, evidence=None):
        import networkx as nx

        out = brute_force_posteriors(self.model, evidence)
        if not nx.is_forest(self.model.graph.to_undirected()):
            name = next(n for n in self.model.node_names if n not in (evidence.hard if evidence else {}))
            p = out[name] + 0.01
            out[name] = p / p.sum()
        return out


@pytest.mark.parametrize("engine, message", [
    (IgnoresSoftEvidence, "differs from the brute-force enumeration"),
    (ForgetsOneHot, "hard evidence"),
    (DropsANode, "no marginal for node"),
    (BadBatch, "batch row"),
    (SwallowsImpossible, "did not raise ImpossibleEvidenceError"),
    (LoopyPretendingExact, "loopy network"),
])
def test_broken_engines_are_caught(engine, message):
    with pytest.raises(AssertionError, match=message):
        check_engine(engine, seed=1)


def test_an_approximate_engine_is_reported_not_failed_on_loops():
    class Approximate(LoopyPretendingExact):
        exact = False

    report = check_engine(Approximate, seed=1)
    assert report.exact is False
    assert 1e-4 < report.max_error_loopy < 0.05
    assert report.max_error_polytree == 0.0


def test_reference_can_be_another_engine():
    report = check_engine(BruteForceEngine, exact_factory=BruteForceEngine, seed=2, n_polytrees=1, n_loopy=1)
    assert report.reference == "exact engine"


@pytest.fixture(scope="module")
def installed_reports() -> dict[str, EngineReport]:
    host = get_host()
    names = host.names("engine")
    exact = host.get("engine", "exact").factory if "exact" in names else None
    reports = {}
    for name in names:
        factory = host.get("engine", name).factory
        # Against brute force always, and against the exact engine when it is installed.
        reports[name] = check_engine(factory, seed=11, n_polytrees=2, n_loopy=2)
        if exact is not None and name != "exact":
            check_engine(factory, exact_factory=exact, seed=12, n_polytrees=1, n_loopy=1)
        print(reports[name].summary())
    return reports


def test_every_installed_engine_conforms(installed_reports):
    assert "pomegranate" in installed_reports
    for name, report in installed_reports.items():
        assert report.max_error_polytree <= 1e-5, report.summary()
        if report.exact:
            assert report.max_error_loopy <= 1e-5, report.summary()


def test_pomegranate_reports_a_loopy_error(installed_reports):
    report = installed_reports["pomegranate"]
    assert report.exact is False
    assert report.max_error_loopy > 1e-6, report.summary()
