"""Mutated documents never crash the loaders.

Hypothesis takes the valid documents of ``tests/bad_input/ok/`` and applies one to three
mutations (delete a key, change a value's type, insert junk, perturb a number); the
loaders must then either build a valid model or raise a clear
:class:`bayesarb.errors.InputError` naming where the problem is -- never another
exception.
"""

from __future__ import annotations

import copy
import math
from pathlib import Path
from typing import Any

import pytest
import yaml
from hypothesis import given
from hypothesis import strategies as st

from bayesarb.bayesnet import BayesianNetwork, bayesnet_from_dict
from bayesarb.behaviornet import BehaviorNetworkSpec, behavior_network_from_dict
from bayesarb.errors import InputError
from bayesarb.scenario import Scenario, scenario_from_dict

OK = Path(__file__).parent / "bad_input" / "ok"
BEHAVIORS = ["follow_light", "go_straight", "turn_left", "turn_right"]

JUNK = st.one_of(
    st.none(),
    st.booleans(),
    st.integers(min_value=-10**6, max_value=10**6),
    st.floats(allow_nan=True, allow_infinity=True),
    st.text(max_size=8),
    st.lists(st.integers(-3, 3), max_size=3),
    st.dictionaries(st.text(max_size=4), st.integers(-2, 2), max_size=2),
    st.sampled_from([[], {}, "", [[0.5, 0.5]], [0.5, 0.5], {"x": 0.5, "y": 0.5}]),
)


def _load(name: str) -> Any:
    return yaml.safe_load((OK / name).read_text())


def _scenario_doc() -> dict[str, Any]:
    doc = _load("scenario.yaml")
    doc["controller"]["behavior_network"] = str(OK / "bn.yaml")
    doc["controller"]["bayesian_network"] = str(OK / "bayes.yaml")
    return doc


def _paths(doc: Any, prefix: tuple[Any, ...] = ()) -> list[tuple[Any, ...]]:
    """Every key path into the document's mappings and lists (the root excluded)."""
    out: list[tuple[Any, ...]] = []
    items = doc.items() if isinstance(doc, dict) else enumerate(doc) if isinstance(doc, list) else []
    for key, value in items:
        out.append(prefix + (key,))
        out.extend(_paths(value, prefix + (key,)))
    return out


def _parent(doc: Any, path: tuple[Any, ...]) -> Any:
    for key in path[:-1]:
        doc = doc[key]
    return doc


@st.composite
def mutated(draw: st.DrawFn, base: dict[str, Any]) -> Any:
    doc = copy.deepcopy(base)
    for _ in range(draw(st.integers(1, 3))):
        paths = _paths(doc)
        if not paths:
            break
        path = draw(st.sampled_from(paths))
        parent, key = _parent(doc, path), path[-1]
        op = draw(st.sampled_from(["delete", "junk", "insert", "perturb"]))
        if op == "delete":
            del parent[key]
        elif op == "junk":
            parent[key] = copy.deepcopy(draw(JUNK))
        elif op == "insert":
            if isinstance(parent, dict):
                parent[draw(st.one_of(st.text(max_size=6), st.integers(0, 3)))] = copy.deepcopy(draw(JUNK))
            else:
                parent.insert(int(key), copy.deepcopy(draw(JUNK)))
        else:
            value = parent[key]
            if isinstance(value, (int, float)) and not isinstance(value, bool):
                factor = draw(st.sampled_from([-1.0, 0.0, 0.5, 2.0, 1e6, math.inf, math.nan]))
                parent[key] = value * factor if not math.isnan(factor) else factor
            else:
                parent[key] = copy.deepcopy(draw(JUNK))
    return doc


def _must_be_clear(load: Any, doc: Any, model_type: type) -> None:
    try:
        model = load(doc)
    except InputError as exc:
        assert str(exc).strip(), "an InputError must carry a message"
        return
    assert isinstance(model, model_type)


SCENARIO = _scenario_doc()
BAYES = _load("bayes.yaml")
BEHAVIOR_NET = _load("bn.yaml")


def test_the_base_documents_are_valid() -> None:
    assert isinstance(scenario_from_dict(copy.deepcopy(SCENARIO)), Scenario)
    assert isinstance(bayesnet_from_dict(copy.deepcopy(BAYES)), BayesianNetwork)
    assert isinstance(behavior_network_from_dict(copy.deepcopy(BEHAVIOR_NET), behaviors=BEHAVIORS),
                      BehaviorNetworkSpec)


@given(mutated(SCENARIO))
def test_mutated_scenarios_load_or_fail_clearly(doc: Any) -> None:
    _must_be_clear(scenario_from_dict, doc, Scenario)


@given(mutated(BAYES))
def test_mutated_bayesian_networks_load_or_fail_clearly(doc: Any) -> None:
    _must_be_clear(bayesnet_from_dict, doc, BayesianNetwork)


@given(mutated(BEHAVIOR_NET))
def test_mutated_behavior_networks_load_or_fail_clearly(doc: Any) -> None:
    _must_be_clear(lambda d: behavior_network_from_dict(d, behaviors=BEHAVIORS), doc, BehaviorNetworkSpec)


@pytest.mark.parametrize("doc", [None, [], "text", 3, {"nodes": None}, {"modules": {}}])
def test_non_documents_are_refused_by_every_loader(doc: Any) -> None:
    for load in (scenario_from_dict, bayesnet_from_dict,
                 lambda d: behavior_network_from_dict(d, behaviors=BEHAVIORS)):
        with pytest.raises(InputError):
            load(doc)
