"""Experiment arms: what ``bayesarb compare --arms`` puts side by side.

An *arm* is a named way of running an episode on a scenario. Two kinds exist:

* **registered arms**: plugins register them with ``bayesarb_register_arms(register)``;
  ``factory(scenario, host)`` returns a controller (``run(seed, trace=False,
  on_tick=None, truth=False) -> EpisodeResult`` and ``close()``). The paper's
  ``baseline`` and ``proposed`` are ordinary registered arms (plugin ``arms``), beside the
  reference arms ``baseline-tiebreak``, ``oracle-bias`` and the Khepera kit's ``reactive``;
* **scenario arms**: a scenario's ``arms:`` block defines arms by name, each a change of
  the scenario's controller (:class:`~bayesarb.scenario.ArmSpec`), so a variant needs no
  code.

Every arm of a comparison runs on the same trial seeds, so trial *k* of every arm starts
from the same layout.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

from .errors import InputError, ScenarioError, UnknownNameError, did_you_mean
from .plugins import PluginHost, get_host
from .scenario import ArmSpec, Scenario

__all__ = ["DEFAULT_ARMS", "DEFAULT_REFERENCE", "arm_names", "describe_arm", "check_arms", "check_scenario_arms",
           "build_arm", "scenario_arm", "parse_arm_list"]

#: the arms ``compare`` runs when none are asked for: the paper's two
DEFAULT_ARMS: tuple[str, ...] = ("baseline", "proposed")
#: the arm every other is tested against by default
DEFAULT_REFERENCE = "baseline"


def _host(host: PluginHost | None) -> PluginHost:
    return host if host is not None else get_host()


def arm_names(scenario: Scenario, host: PluginHost | None = None) -> list[str]:
    """Every arm this scenario can run: the registered ones and its own ``arms:``."""
    return sorted(set(_host(host).names("arm")) | set(scenario.arms))


def describe_arm(scenario: Scenario, name: str, host: PluginHost | None = None) -> str:
    """One line on what an arm is (its description), for tables and listings."""
    if name in scenario.arms:
        return scenario.arms[name].description or f"defined in {scenario.source or 'the scenario'}"
    item = _host(host).items["arm"].get(name)
    return str(item.metadata.get("description", "")) if item is not None else ""


def parse_arm_list(text: str | None, option: str = "--arms") -> list[str] | None:
    """``"a,b,c"`` -> ``["a", "b", "c"]`` (``None`` stays ``None``); an empty name is bad input."""
    if text is None:
        return None
    names = [t.strip() for t in str(text).split(",")]
    if not names or any(not n for n in names):
        raise InputError(f"{option} takes a comma-separated list of arm names, got {text!r}", key_path=option)
    return names


def check_arms(scenario: Scenario, arms: Sequence[str], host: PluginHost | None = None,
               reference: str | None = None, option: str = "--arms") -> None:
    """Refuse, as bad input naming the scenario file, an arm list that cannot run.

    * a scenario arm whose name a plugin registers too (``arms.NAME``);
    * an unknown arm (with "did you mean");
    * an arm named twice;
    * a ``reference`` that is not among the arms.
    """
    host = _host(host)
    src = scenario.source
    registered = host.items["arm"]
    for name in scenario.arms:
        if name in registered:
            raise ScenarioError(f"arm '{name}' is already registered by plugin '{registered[name].plugin}'; "
                                "give the scenario's arm another name", file=src, key_path=f"arms.{name}")
    known = arm_names(scenario, host)
    seen: set[str] = set()
    for name in arms:
        if name not in known:
            raise UnknownNameError("arm", name, known, file=src, key_path=option)
        if name in seen:
            raise InputError(f"arm '{name}' is named twice", file=src, key_path=option)
        seen.add(name)
    if reference is not None and reference not in seen:
        raise InputError(f"the reference arm '{reference}' is not among the arms ({', '.join(arms)})"
                         + did_you_mean(reference, arms), file=src, key_path="--reference")


def check_scenario_arms(scenario: Scenario, host: PluginHost | None = None) -> None:
    """Build (and close) every arm the scenario's ``arms:`` block defines, so that a broken
    arm is bad input naming its key (``arms.NAME...``) even when it is not among the arms
    a command runs: a scenario file with a broken arm is a broken file."""
    for name in scenario.arms:
        build_arm(scenario, name, host).close()


def scenario_arm(scenario: Scenario, name: str) -> tuple[Scenario, dict[str, Any]]:
    """A scenario arm as (the scenario with its controller changed, Controller options)."""
    spec: ArmSpec = scenario.arms[name]
    changes = {f"controller.{k}": v for k, v in spec.controller_changes(scenario.controller).items()}
    changed = scenario.with_overrides(**changes)
    options: dict[str, Any] = {"bias": "bayes" if spec.bias else "off"}
    return changed, options


def build_arm(scenario: Scenario, name: str, host: PluginHost | None = None) -> Any:
    """What runs the episodes of arm ``name`` on ``scenario`` (a scenario arm first)."""
    host = _host(host)
    if name in scenario.arms:
        from .control import Controller  # the control loop pulls in the plugin host

        changed, options = scenario_arm(scenario, name)
        try:
            return Controller(changed, arm=name, host=host, **options)
        except InputError as exc:
            _blame_the_arm(exc, scenario, name)
            raise
    item = host.get("arm", name, file=scenario.source, key_path="--arms")
    return item.factory(scenario, host)


def _blame_the_arm(exc: InputError, scenario: Scenario, name: str) -> None:
    """An error the changed controller reports at ``controller.KEY...`` of the scenario
    file is about the arm when the arm sets that key: name the arm's key instead
    (``arms.cautious.parameters.theta``), since the file's controller has no such value."""
    rest = exc.key_path.removeprefix("controller.")
    if rest == exc.key_path or exc.file != (None if scenario.source is None else str(scenario.source)):
        return
    spec: ArmSpec = scenario.arms[name]
    key, _, sub = rest.partition(".")
    value = getattr(spec, key, None)
    if isinstance(value, dict):
        sets = sub.split(".")[0] in value if sub else bool(value)
    else:
        sets = value is not None
    if sets:
        exc.key_path = f"arms.{name}.{rest}"
        exc.args = (exc._render(),)
