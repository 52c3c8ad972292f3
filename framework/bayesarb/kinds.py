"""Which kind of file a document is: a scenario, a sweep, a Bayesian network or a behavior
network -- read from its keys, the one rule for ``bayesarb validate`` (which checks each
file as its kind) and for every loader (which refuses a file of another kind by name,
instead of listing the keys its own kind misses).

A list of mappings is an evidence sequence (``infer --sequence``) unless its rows hold a
file's top-level keys, a mapping with
``nodes`` or ``effects`` a Bayesian network, one with ``modules`` a
behavior network, one with ``scenario`` and ``grid`` or ``random`` a sweep file, anything
else a scenario; a file with only ``extends:`` and changes has the kind of the file it
extends.
"""

from __future__ import annotations

import functools
from collections.abc import Mapping
from pathlib import Path
from typing import Any

from .errors import BayesarbError, InputError
from .extends import BAYESNET_EXTEND_KEYS, BEHAVIORNET_EXTEND_KEYS, EXTENDS_KEY

__all__ = ["KIND_BAYESNET", "KIND_BEHAVIORNET", "KIND_SCENARIO", "KIND_SWEEP", "KIND_SEQUENCE", "detect_kind",
           "refuse_other_kind"]

KIND_BAYESNET = "bayesian_network"
KIND_BEHAVIORNET = "behavior_network"
KIND_SCENARIO = "scenario"
KIND_SWEEP = "sweep"
KIND_SEQUENCE = "evidence_sequence"

#: each kind in words, and the command that takes it
_WORDS = {KIND_BAYESNET: "a Bayesian network", KIND_BEHAVIORNET: "a behavior network",
          KIND_SCENARIO: "a scenario", KIND_SWEEP: "a sweep file", KIND_SEQUENCE: "an evidence sequence"}
_TAKEN_BY = {KIND_BAYESNET: "'bayesarb infer' queries it", KIND_BEHAVIORNET: "'bayesarb spread' runs it alone",
             KIND_SCENARIO: "'bayesarb run', 'compare' and 'explain' run it",
             KIND_SWEEP: "'bayesarb sweep' runs it",
             KIND_SEQUENCE: "'bayesarb infer NETWORK --sequence FILE' filters it"}


def detect_kind(doc: Any, file: str | None = None) -> str:
    """The kind of a parsed document (see the module docstring)."""
    from .behaviornet import _TOP_KEYS as _BEHAVIORNET_TOP_KEYS
    from .fileio import load_yaml
    from .resources import resolve_model_path

    if isinstance(doc, list) and doc and all(row is None or isinstance(row, Mapping) for row in doc):
        # rows of evidence, unless they hold a file's top-level keys (a scenario or a network
        # written as a list by mistake: its own loader says it must be a mapping)
        top = _SHARED_KEYS.union(*_own_keys().values())
        if not any(str(k) in top for row in doc if row for k in row):
            return KIND_SEQUENCE
    if isinstance(doc, Mapping) and ("nodes" in doc or "effects" in doc
                                     or any(k in doc for k in BAYESNET_EXTEND_KEYS)):
        return KIND_BAYESNET
    if isinstance(doc, Mapping) and ("modules" in doc or any(k in doc for k in BEHAVIORNET_EXTEND_KEYS)):
        return KIND_BEHAVIORNET
    if isinstance(doc, Mapping) and EXTENDS_KEY in doc and "controller" not in doc:
        if isinstance(doc[EXTENDS_KEY], str):
            try:
                base = resolve_model_path(doc[EXTENDS_KEY], Path(file).parent if file else None)
                return detect_kind(load_yaml(base), str(base))
            except (BayesarbError, RecursionError):
                pass
        # the base cannot tell (missing, a cycle, not a name): the file's own keys do, and
        # that kind's loader reports what is wrong with its extends:
        own = set(_BEHAVIORNET_TOP_KEYS) - {"name", "description"}
        return KIND_BEHAVIORNET if any(k in doc for k in own) else KIND_BAYESNET
    if isinstance(doc, Mapping) and "scenario" in doc and ("grid" in doc or "random" in doc):
        return KIND_SWEEP  # a scenario has neither key
    return KIND_SCENARIO


#: top-level keys files of several kinds have
_SHARED_KEYS = frozenset({"name", "description", "seed", "arms", EXTENDS_KEY})


@functools.lru_cache(maxsize=1)
def _own_keys() -> dict[str, frozenset[str]]:
    """Per kind, the top-level keys only a file of that kind has (not :data:`_SHARED_KEYS`)."""
    from .behaviornet import _TOP_KEYS as behavior_keys
    from .scenario import Scenario
    from .sweep import SweepFile

    # (``source`` is a field the scenario loader sets, not a key of the file)
    return {KIND_SCENARIO: frozenset(Scenario.model_fields) - _SHARED_KEYS - {"source"},
            KIND_SWEEP: frozenset(SweepFile.model_fields) - _SHARED_KEYS,
            KIND_BAYESNET: frozenset({"nodes", "effects", "temporal", *BAYESNET_EXTEND_KEYS}),
            KIND_BEHAVIORNET: frozenset(behavior_keys) - _SHARED_KEYS | frozenset(BEHAVIORNET_EXTEND_KEYS)}


def refuse_other_kind(doc: Any, expected: str, file: object, error: type[InputError] = InputError) -> None:
    """Raise ``error`` naming ``file`` when ``doc``, read where ``expected`` is, is plainly a
    file of another kind: it has keys of that kind and none of ``expected``'s own (one that
    has any is meant as ``expected``, and its loader says what is wrong with it)."""
    if not isinstance(doc, Mapping):  # only a list can be a sequence, and telling needs no file read
        if expected != KIND_SEQUENCE and detect_kind(doc) == KIND_SEQUENCE:
            raise error(f"is {_WORDS[KIND_SEQUENCE]}, not {_WORDS[expected]} ({_TAKEN_BY[KIND_SEQUENCE]})",
                        file=file)
        return
    keys = {str(k) for k in doc}
    own = _own_keys()
    if keys & own[expected]:
        return
    kind = detect_kind(doc, None if file is None else str(file))
    if kind == expected or not keys & own[kind]:
        return
    raise error(f"is {_WORDS[kind]}, not {_WORDS[expected]} ({_TAKEN_BY[kind]})", file=file)
