"""``bayesarb validate FILE... [--json]``: check scenario, Bayesian network and behavior
network files.

The kind is read from the document: a mapping with ``nodes`` is a Bayesian network,
one with ``modules`` a behavior network, one with ``scenario`` and ``grid`` or ``random`` a
sweep file (checked as ``bayesarb sweep --dry-run`` checks it), anything else a scenario (a file with only
``extends:`` and changes has the kind of the file it extends). A FILE may be a package
resource (``bayesarb:paper_bayes``).

A scenario is checked exactly as ``bayesarb run`` would build it — by building the
run's controller for the arm that needs the most (the proposed arm when the scenario has
a Bayesian network), without running an episode: every plugin name (world, engine,
dynamics, perception, sensors, behaviors, motions) with "did you mean" on a typo, the
options given to each of their factories (``controller.engine_options.sample`` is an
unknown option with its key path), the networks it references, and every
cross-reference between them: an effect's module, the perception's propositions for
every precondition, its evidence nodes' states, and the behaviors it can report as the
previous behavior. Exit code 0 when every file is valid, 2 otherwise; one line per
file either way. A behavior network warning (a goal no module achieves, a protected goal
no module threatens) does not fail the file: it is printed on stderr, one a line.
``--json`` prints ``{"files": [{"file", "kind", "ok", "error", "warnings"}]}``.
"""

from __future__ import annotations

import argparse
import json
import sys
import warnings
from collections.abc import Mapping
from pathlib import Path
from typing import Any

from ..bayesnet import load_bayesnet
from ..errors import BayesarbError, InputError
from ..behaviornet import BehaviorNetworkWarning
from ..fileio import load_yaml
from ..kinds import KIND_BAYESNET, KIND_BEHAVIORNET, KIND_SCENARIO, KIND_SEQUENCE, KIND_SWEEP, detect_kind
from ..resources import resolve_model_path

__all__ = ["run", "validate_file", "detect_kind", "KIND_BAYESNET", "KIND_BEHAVIORNET", "KIND_SCENARIO",
           "KIND_SWEEP"]

def _behaviornet_loader() -> Any:
    from ..behaviornet import load_behavior_network

    return load_behavior_network


def _check_scenario(path: Path) -> None:
    from ..control import Controller
    from ..scenario import load_scenario

    from ..arms import check_arms, check_scenario_arms
    from ..expect import check_expect

    scenario = load_scenario(path)
    check_expect(scenario)
    arm = "proposed" if scenario.controller.bayesian_network is not None else "baseline"
    controller = Controller(scenario, arm=arm)  # builds and cross-checks everything; runs nothing
    try:
        controller.make_world()  # and the world, against the capabilities the sensors require
    finally:
        controller.close()
    # every arm the scenario defines is a change of that controller: built and checked too
    check_arms(scenario, list(scenario.arms), option="arms")
    check_scenario_arms(scenario)
    if scenario.expect is not None and scenario.expect.arm != arm:
        # the expectations' arm, whose network expect.behaviors_present / _absent name
        from ..arms import build_arm

        build_arm(scenario, scenario.expect.arm).close()


def validate_file(path: str) -> dict[str, Any]:
    """Validate one file: ``{"file", "kind", "ok", "error", "warnings"}`` (``error`` is
    ``None`` when ok; ``warnings`` lists the behavior network warnings, of the file or of
    the networks a scenario refers to, each once)."""
    result: dict[str, Any] = {"file": str(path), "kind": None, "ok": False, "error": None, "warnings": []}
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always", BehaviorNetworkWarning)
        _validate_into(result, path)
    for w in caught:
        if issubclass(w.category, BehaviorNetworkWarning):
            if str(w.message) not in result["warnings"]:
                result["warnings"].append(str(w.message))
        else:  # not ours to report: shown as Python would have
            warnings.showwarning(w.message, w.category, w.filename, w.lineno)
    return result


def _validate_into(result: dict[str, Any], path: str) -> None:
    try:
        full = resolve_model_path(path)
        doc = load_yaml(full, InputError)
        kind = detect_kind(doc, str(full))
        result["kind"] = kind
        if kind == KIND_BAYESNET:
            load_bayesnet(full)
        elif kind == KIND_BEHAVIORNET:
            _behaviornet_loader()(full)
        elif kind == KIND_SEQUENCE:
            from .infer import read_sequence_rows

            read_sequence_rows(str(full))  # its shape; its nodes and states only a network can check
        elif kind == KIND_SWEEP:
            from ..sweep import load_sweep

            load_sweep(full)  # every point's scenario built and checked, as sweep --dry-run does
        else:
            _check_scenario(full)
    except BayesarbError as exc:
        result["error"] = str(exc)
        return
    result["ok"] = True


def run(args: argparse.Namespace) -> int:
    results = [validate_file(f) for f in args.files]
    if args.json:
        print(json.dumps({"files": results}, indent=2))
    else:
        for r in results:
            for w in r["warnings"]:
                print(f"bayesarb validate: warning: {w}", file=sys.stderr)
            kind = (r["kind"] or "unreadable").replace("_", " ")
            if r["ok"]:
                print(f"OK    {r['file']} ({kind})")
            else:
                print(f"FAIL  {r['error']}" if r["error"].startswith(r["file"]) else f"FAIL  {r['file']}: {r['error']}")
    return 0 if all(r["ok"] for r in results) else 2
