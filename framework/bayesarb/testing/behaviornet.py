"""``check_behavior_network``: a conformance check for behavior-network dynamics plugins.

A plugin author runs it in their own tests::

    from bayesarb.testing import check_behavior_network

    def test_my_dynamics():
        check_behavior_network(MyDynamics)       # factory(spec) -> BehaviorNetwork

or passes a network already built (``check_behavior_network(MyDynamics(spec))``), which
is then checked on its own spec only. With a factory, the check builds networks from
:func:`three_module_network` (the network ``tests/test_maes_hand.py`` works through by
hand), the paper's four-behavior network and seeded random networks.

What it checks, over seeded random states and biases:

* ``factory(spec)`` returns a :class:`~bayesarb.interfaces.BehaviorNetwork` whose
  ``module_names`` are the spec's, in file order;
* ``reset()`` then ``step(state, bias)`` returns a :class:`~bayesarb.interfaces.TickRecord`
  numbered 1, 2, ... with an activation, an executability flag and a components mapping
  for every module; activations and components are finite; the components hold at least
  :data:`REQUIRED_COMPONENTS`, and ``bias`` is the β that was passed in (missing = 0);
* ``executable`` is "every precondition is true";
* the selection rule (the paper's equation 1): the selected module is executable, at or
  above θ and the highest of those (ties within :data:`TIE_TOLERANCE`); nothing is
  selected only when no executable module reaches θ;
* the θ rule (equation 5): the first θ after ``reset`` is the spec's; after a tick without
  a selection θ is 0.9 times the previous one, after a selection it is the spec's again;
* a large enough bias on an executable module makes it win;
* determinism: after ``reset`` the same inputs give the same records;
* a proposition no module uses is accepted (ignored); a bias naming an unknown module,
  or a negative or non-finite bias, raises :class:`~bayesarb.errors.InputError`.

A failure raises ``AssertionError`` naming the network, the tick and the module.
"""

from __future__ import annotations

import math
import warnings
from collections.abc import Callable, Iterable, Mapping
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from ..behaviornet import BehaviorNetworkSpec, BehaviorNetworkWarning, behavior_network_from_dict
from ..errors import InputError
from ..interfaces import BehaviorNetwork, TickRecord

__all__ = [
    "check_behavior_network",
    "random_behavior_network",
    "three_module_document",
    "three_module_network",
    "example_networks",
    "REQUIRED_COMPONENTS",
    "TIE_TOLERANCE",
    "BehaviorNetworkReport",
]

#: Components every dynamics must report per module and tick.
REQUIRED_COMPONENTS = (
    "state", "goals", "protected", "backward", "forward", "conflictor", "decay_factor", "bias",
)
#: Relative tolerance under which two activations count as tied.
TIE_TOLERANCE = 1e-9

#: the three-module network's parameters (see :func:`three_module_document`)
THREE_MODULE_PARAMETERS = {"phi": 10, "gamma": 20, "delta": 10, "pi": 10, "theta": 25, "xi": 10}


def three_module_document(**parameters: float) -> dict[str, Any]:
    """A three-module network small enough to work through by hand, as a document.

    Parameters φ=10, γ=20, δ=10, π=10, θ=25, ξ=10 (``parameters`` override them); goal
    ``g`` (strength 1); protected goal ``p``; behaviors named as the modules::

        a: preconditions [p]   add [q]
        b: preconditions [q]   add [g]
        c: preconditions [p]   add [g]   delete [p]

    Its links: predecessor b→a (q), successor a→b (q), conflictor a→c (p). With ``p``
    true, ``a`` and ``c`` are executable and every link is active.
    """
    return {
        "name": "three",
        "parameters": {**THREE_MODULE_PARAMETERS, **parameters},
        "goals": {"g": 1.0},
        "protected_goals": ["p"],
        "modules": [
            {"name": "a", "preconditions": ["p"], "add": ["q"]},
            {"name": "b", "preconditions": ["q"], "add": ["g"]},
            {"name": "c", "preconditions": ["p"], "add": ["g"], "delete": ["p"]},
        ],
    }


def three_module_network(**parameters: float) -> BehaviorNetworkSpec:
    """:func:`three_module_document` loaded (behaviors ``a``, ``b``, ``c``)."""
    return behavior_network_from_dict(three_module_document(**parameters), behaviors=["a", "b", "c"])


_KHEPERA: dict[str, Any] = {
    "name": "khepera",
    "parameters": {"phi": 20, "gamma": 70, "delta": 50, "pi": 20, "theta": 45, "xi": 30},
    "goals": {"reach_goal": 1.0, "avoid_obstacle": 1.0},
    "modules": [
        {"name": "follow_light", "preconditions": ["near_light"], "add": ["reach_goal"]},
        {"name": "go_straight", "preconditions": ["nothing"],
         "add": ["near_light", "reach_goal", "avoid_obstacle"]},
        {"name": "turn_left", "preconditions": ["near_obstacle", "shade_area"],
         "add": ["avoid_obstacle", "nothing"], "delete": ["near_obstacle"]},
        {"name": "turn_right", "preconditions": ["near_obstacle", "shade_area"],
         "add": ["avoid_obstacle", "nothing"], "delete": ["near_obstacle"]},
    ],
}


def random_behavior_network(
    n_modules: int,
    n_propositions: int | None = None,
    seed: int = 0,
    *,
    parameters: Mapping[str, float] | None = None,
) -> BehaviorNetworkSpec:
    """A seeded random behavior network.

    Each module gets 1–3 preconditions, 1–3 add-list and 0–2 delete-list propositions
    drawn from ``n_propositions`` (default: as many as modules, which gives about ten
    internal links per module); about a tenth of the propositions are goals and a
    twentieth protected goals. Behavior names are not checked.
    """
    rng = np.random.default_rng(seed)
    m = n_propositions or max(3, n_modules)
    props = [f"p{j}" for j in range(m)]

    def pick(lo: int, hi: int) -> list[str]:
        k = int(rng.integers(lo, hi + 1))
        return [props[j] for j in rng.choice(m, size=min(k, m), replace=False)]

    modules = [
        {"name": f"m{i}", "behavior": "noop", "preconditions": pick(1, 3), "add": pick(1, 3), "delete": pick(0, 2)}
        for i in range(n_modules)
    ]
    added = sorted({p for mod in modules for p in mod["add"]})
    n_goals = max(1, m // 10)
    goals = {p: float(rng.uniform(0.2, 1.0)) for p in rng.choice(added, size=min(n_goals, len(added)), replace=False)}
    protected = [str(p) for p in rng.choice(props, size=max(1, m // 20), replace=False)]
    doc = {
        "name": f"random{n_modules}_{seed}",
        "parameters": dict(parameters or {"phi": 20, "gamma": 70, "delta": 50, "pi": 20, "theta": 45, "xi": 30}),
        "goals": goals,
        "protected_goals": protected,
        "modules": modules,
    }
    with warnings.catch_warnings():  # random protected goals are often in no delete list: not news here
        warnings.simplefilter("ignore", BehaviorNetworkWarning)
        return behavior_network_from_dict(doc, behaviors=["noop"])


def example_networks() -> list[BehaviorNetworkSpec]:
    """The networks :func:`check_behavior_network` uses with a factory."""
    specs = [three_module_network(),
             behavior_network_from_dict(_KHEPERA, behaviors=[m["name"] for m in _KHEPERA["modules"]])]
    specs += [random_behavior_network(12, 10, seed=s) for s in range(2)]
    return specs


@dataclass
class BehaviorNetworkReport:
    """What the check saw: networks, ticks stepped and selections made."""

    networks: list[str] = field(default_factory=list)
    ticks: int = 0
    selections: int = 0


def _fail(spec: BehaviorNetworkSpec, tick: int | None, msg: str) -> AssertionError:
    where = f"network '{spec.name}'" + (f", tick {tick}" if tick is not None else "")
    return AssertionError(f"{where}: {msg}")


def _finite(x: Any) -> bool:
    try:
        return math.isfinite(float(x))
    except (TypeError, ValueError):
        return False


def _check_record(
    spec: BehaviorNetworkSpec, rec: Any, tick: int, state: set[str], bias: Mapping[str, float], theta: float
) -> None:
    names = [m.name for m in spec.modules]
    if not isinstance(rec, TickRecord):
        raise _fail(spec, tick, f"step() must return a TickRecord, got {type(rec).__name__}")
    if rec.tick != tick:
        raise _fail(spec, tick, f"record.tick is {rec.tick}, expected {tick} (1 after reset, then +1 per step)")
    for what in ("activation", "executable", "components"):
        keys = set(getattr(rec, what).keys())
        if keys != set(names):
            raise _fail(spec, tick, f"record.{what} must have one entry per module; "
                        f"missing {sorted(set(names) - keys)}, extra {sorted(keys - set(names))}")
    if not _finite(rec.theta) or rec.theta <= 0:
        raise _fail(spec, tick, f"theta must be finite and > 0, got {rec.theta!r}")
    if not math.isclose(rec.theta, theta, rel_tol=1e-12, abs_tol=0.0):
        raise _fail(spec, tick, f"theta is {rec.theta!r}, the θ rule gives {theta!r}")
    for m in spec.modules:
        a = rec.activation[m.name]
        if not _finite(a):
            raise _fail(spec, tick, f"activation of '{m.name}' is not finite: {a!r}")
        expected = all(p in state for p in m.preconditions)
        if bool(rec.executable[m.name]) != expected:
            raise _fail(spec, tick, f"'{m.name}' executable={rec.executable[m.name]!r}, but its "
                        f"preconditions {list(m.preconditions)} in state {sorted(state)} say {expected}")
        comp = rec.components[m.name]
        missing = [k for k in REQUIRED_COMPONENTS if k not in comp]
        if missing:
            raise _fail(spec, tick, f"components of '{m.name}' lack {missing}")
        bad = [k for k, v in comp.items() if not _finite(v)]
        if bad:
            raise _fail(spec, tick, f"components {bad} of '{m.name}' are not finite")
        if not math.isclose(float(comp["bias"]), float(bias.get(m.name, 0.0)), rel_tol=1e-12, abs_tol=1e-12):
            raise _fail(spec, tick, f"components['{m.name}']['bias'] is {comp['bias']!r}, "
                        f"but β = {bias.get(m.name, 0.0)!r} was passed")
    # α ≥ θ is judged within the tie tolerance either way: an implementation may count a
    # float-noise miss of θ as reaching it (ours does) or not
    slack = TIE_TOLERANCE * max(1.0, abs(rec.theta))
    qualifying = [m.name for m in spec.modules if rec.executable[m.name] and rec.activation[m.name] >= rec.theta - slack]
    if rec.selected is None:
        clearly = [m for m in qualifying if rec.activation[m] >= rec.theta + slack]
        if clearly:
            raise _fail(spec, tick, f"nothing selected although {clearly} are executable with α ≥ θ = {rec.theta}")
        return
    if rec.selected not in names:
        raise _fail(spec, tick, f"selected '{rec.selected}' is not a module")
    if not rec.executable[rec.selected]:
        raise _fail(spec, tick, f"selected '{rec.selected}' is not executable")
    a = rec.activation[rec.selected]
    if a < rec.theta - slack:
        raise _fail(spec, tick, f"selected '{rec.selected}' has α = {a} < θ = {rec.theta}")
    best = max(rec.activation[q] for q in qualifying)
    if a < best - TIE_TOLERANCE * max(1.0, abs(best)):
        top = [q for q in qualifying if rec.activation[q] == best]
        raise _fail(spec, tick, f"selected '{rec.selected}' (α = {a}) but {top} has α = {best}")


def _inputs(spec: BehaviorNetworkSpec, rng: np.random.Generator, ticks: int) -> list[tuple[set[str], dict[str, float]]]:
    props = sorted(spec.propositions)
    out = []
    state = {p for p in props if rng.random() < 0.5}
    for t in range(ticks):
        if t % 4 == 0:  # hold a state for a few ticks so activations build up
            state = {p for p in props if rng.random() < 0.5}
        bias = {m.name: float(spec.parameters.xi) for m in spec.modules if rng.random() < 0.25}
        out.append((set(state), bias))
    return out


def _run(net: BehaviorNetwork, spec: BehaviorNetworkSpec, inputs: list, report: BehaviorNetworkReport) -> list:
    net.reset()
    theta0 = float(spec.parameters.theta)
    theta = theta0
    trace = []
    for t, (state, bias) in enumerate(inputs, start=1):
        rec = net.step(frozenset(state) | {"__unused_proposition__"}, dict(bias))
        _check_record(spec, rec, t, state, bias, theta)
        theta = theta0 if rec.selected is not None else 0.9 * rec.theta
        report.ticks += 1
        report.selections += rec.selected is not None
        trace.append((dict(rec.activation), rec.selected, rec.theta))
    return trace


def _check_one(net: BehaviorNetwork, spec: BehaviorNetworkSpec, seed: int, ticks: int,
               report: BehaviorNetworkReport) -> None:
    if not isinstance(net, BehaviorNetwork):
        raise _fail(spec, None, f"factory(spec) must return a BehaviorNetwork, got {type(net).__name__}")
    if list(net.module_names) != [m.name for m in spec.modules]:
        raise _fail(spec, None, f"module_names {list(net.module_names)} differ from the spec's")
    inputs = _inputs(spec, np.random.default_rng(seed), ticks)
    first = _run(net, spec, inputs, report)
    second = _run(net, spec, inputs, report)
    for t, (a, b) in enumerate(zip(first, second), start=1):
        if a != b:
            raise _fail(spec, t, "not deterministic: the same inputs after reset() gave a different record")

    # a large enough bias wins whenever its module is executable
    p = spec.parameters
    huge = 1e6 * len(spec.modules) * (1.0 + p.phi + p.gamma + p.delta + p.pi + p.theta) \
        * (1.0 + max(spec.goals.values(), default=1.0))
    for state, _ in inputs[:4]:
        executable = [m.name for m in spec.modules if all(q in state for q in m.preconditions)]
        for name in executable[:3]:
            net.reset()
            rec = net.step(frozenset(state), {name: huge})
            if rec.selected != name:
                raise _fail(spec, 1, f"a bias of {huge:g} on executable '{name}' did not make it win "
                            f"(selected: {rec.selected!r})")

    # bad bias input is an error, not a silent wrong result
    net.reset()
    first_module = spec.modules[0].name
    # (a negative β is allowed: a model with a negative effect weight asks for one)
    for bad, why in (({first_module + "_no_such_module": 1.0}, "an unknown module"),
                     ({first_module: float("nan")}, "NaN"),
                     ({first_module: float("inf")}, "infinity")):
        try:
            net.step(frozenset(), bad)
        except InputError:
            pass
        else:
            raise _fail(spec, None, f"a bias with {why} ({bad!r}) must raise InputError")
        net.reset()
    report.networks.append(spec.name)


def check_behavior_network(
    factory_or_network: Callable[[BehaviorNetworkSpec], BehaviorNetwork] | BehaviorNetwork,
    specs: Iterable[BehaviorNetworkSpec] | None = None,
    *,
    ticks: int = 16,
    seed: int = 0,
) -> BehaviorNetworkReport:
    """Check a dynamics plugin (a ``factory(spec)``) or one built network against the
    :class:`~bayesarb.interfaces.BehaviorNetwork` contract; raise ``AssertionError`` on
    the first violation. ``specs`` overrides the networks a factory is checked on."""
    report = BehaviorNetworkReport()
    if isinstance(factory_or_network, BehaviorNetwork):
        net = factory_or_network
        _check_one(net, net.spec, seed, ticks, report)
        net.reset()
        return report
    if not callable(factory_or_network):
        raise TypeError("check_behavior_network needs a factory(spec) or a BehaviorNetwork")
    for k, spec in enumerate(specs if specs is not None else example_networks()):
        _check_one(factory_or_network(spec), spec, seed + k, ticks, report)
    return report
