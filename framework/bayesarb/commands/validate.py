"""``bayesarb validate FILE... [--json]``: check scenario, Bayesian network and behavior
network files.

The kind is read from the document: a mapping with ``nodes`` is a Bayesian network,
one with ``modules`` a behavior network, anything else a scenario. A scenario is
checked further: the networks it references must load, and the world, engine,
dynamics, perception and motion names it uses must be registered by some plugin (with
"did you mean" on a typo), and everything a run builds is built once (perception,
sensors, motions, behaviors, engine) so that their parameters and the names that must
match between the files are checked too. Exit code 0 when every file is valid, 2 otherwise; one line
per file either way. ``--json`` prints ``{"files": [{"file", "kind", "ok", "error"}]}``.
"""

from __future__ import annotations

import argparse
import json
from collections.abc import Mapping
from pathlib import Path
from typing import Any

from ..bayesnet import bayesnet_from_dict, load_bayesnet
from ..errors import BayesarbError, InputError, ModelError, ScenarioError
from ..fileio import load_yaml

__all__ = ["run", "validate_file", "detect_kind"]

KIND_BAYESNET = "bayesian_network"
KIND_BEHAVIORNET = "behavior_network"
KIND_SCENARIO = "scenario"


def detect_kind(doc: Any) -> str:
    """The kind of a parsed document (see the module docstring)."""
    if isinstance(doc, Mapping) and "nodes" in doc:
        return KIND_BAYESNET
    if isinstance(doc, Mapping) and "modules" in doc:
        return KIND_BEHAVIORNET
    return KIND_SCENARIO


def _behaviornet_loader() -> Any:
    from ..behaviornet import load_behavior_network

    return load_behavior_network


def _check_scenario(path: Path, doc: Any) -> None:
    from ..plugins import get_host
    from ..scenario import scenario_from_dict

    scenario = scenario_from_dict(doc, file=path)
    ctrl = scenario.controller
    if ctrl.bayesian_network is not None:
        try:
            load_bayesnet(ctrl.bayesian_network)
        except InputError as exc:
            raise ScenarioError(f"the referenced Bayesian network is invalid: {exc}", file=path,
                                key_path="controller.bayesian_network") from None
    try:
        _behaviornet_loader()(ctrl.behavior_network)
    except InputError as exc:
        raise ScenarioError(f"the referenced behavior network is invalid: {exc}", file=path,
                            key_path="controller.behavior_network") from None
    host = get_host()
    host.get("world", scenario.world, file=path, key_path="world")
    host.get("engine", ctrl.engine, file=path, key_path="controller.engine")
    host.get("dynamics", ctrl.dynamics, file=path, key_path="controller.dynamics")
    host.get("perception", ctrl.perception, file=path, key_path="controller.perception")
    for i, spec in enumerate(scenario.moving_obstacles):
        host.get("motion", spec.motion, file=path, key_path=["moving_obstacles", i, "motion"])
    # build what a run builds (perception, sensors, motions, dynamics, behaviors, engine),
    # without a world: every parameter and every name is checked against what will exist
    from ..control import Controller

    arm = "proposed" if ctrl.bayesian_network is not None else "baseline"
    Controller(scenario, arm=arm, host=host).close()


def validate_file(path: str) -> dict[str, Any]:
    """Validate one file: ``{"file", "kind", "ok", "error"}`` (``error`` is ``None`` when ok)."""
    result: dict[str, Any] = {"file": str(path), "kind": None, "ok": False, "error": None}
    try:
        doc = load_yaml(path, InputError)
        kind = detect_kind(doc)
        result["kind"] = kind
        if kind == KIND_BAYESNET:
            bayesnet_from_dict(doc, file=str(path))
        elif kind == KIND_BEHAVIORNET:
            _behaviornet_loader()(path)
        else:
            _check_scenario(Path(path), doc)
    except (BayesarbError, ModelError) as exc:
        result["error"] = str(exc)
        return result
    result["ok"] = True
    return result


def run(args: argparse.Namespace) -> int:
    results = [validate_file(f) for f in args.files]
    if args.json:
        print(json.dumps({"files": results}, indent=2))
    else:
        for r in results:
            kind = (r["kind"] or "unreadable").replace("_", " ")
            if r["ok"]:
                print(f"OK    {r['file']} ({kind})")
            else:
                print(f"FAIL  {r['error']}" if r["error"].startswith(r["file"]) else f"FAIL  {r['file']}: {r['error']}")
    return 0 if all(r["ok"] for r in results) else 2
