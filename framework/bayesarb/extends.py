"""``extends:`` for Bayesian network and behavior network files: change a model instead
of copying it.

A file that says ``extends: REF`` (a path relative to the file, or a package resource
such as ``bayesarb:paper_bayes``) starts from that model, fully loaded and validated on
its own, and applies its own keys on top:

Bayesian network
    ``nodes``: a node with the name of a base node replaces it in place; a new name is
    appended. ``effects``: the effects given for a node replace every base effect on that
    node; effects on other nodes are kept. ``remove_nodes`` / ``remove_effects`` (lists
    of node names) drop base entries. ``add_states: {NODE: {NEW: LIKE}}`` adds the state
    ``NEW`` to ``NODE`` behaving like its state ``LIKE``: the node's own CPT gets a copy of
    the ``LIKE`` column (each row renormalised) and every child's CPT a copy of the
    ``LIKE`` slice, so a new behavior can join ``previous_behavior`` without rewriting
    the CPTs that depend on it. ``name`` and ``description`` replace the base's.

Behavior network
    ``parameters`` and ``goals`` are merged key by key; ``modules`` replace base modules
    of the same name in place or are appended; ``remove_modules`` drops base modules;
    ``add_preconditions: {MODULE: [PROP, ...]}`` appends preconditions to base modules
    (``"*"``: to every base module, whatever modules the base has or later gains);
    ``protected_goals``, ``name`` and ``description`` replace the base's.

Extension chains are allowed (a file may extend a file that extends another); a cycle is
an error naming the files.
"""

from __future__ import annotations

import contextlib
from collections.abc import Callable, Iterator, Mapping
from pathlib import Path
from typing import Any

import numpy as np

from .errors import ModelError, UnknownNameError, name_problem
from .fileio import symlink_loop
from .resources import resolve_model_path

__all__ = ["EXTENDS_KEY", "BAYESNET_EXTEND_KEYS", "BEHAVIORNET_EXTEND_KEYS", "extend_bayesnet_doc",
           "extend_behaviornet_doc", "recording_bases"]

EXTENDS_KEY = "extends"
BAYESNET_EXTEND_KEYS = ("remove_nodes", "remove_effects", "add_states")
BEHAVIORNET_EXTEND_KEYS = ("remove_modules", "add_preconditions")
#: the ``add_preconditions`` key that stands for every module of the base
EVERY_MODULE = "*"

class UnknownNameInExtensionError(UnknownNameError, ModelError):
    """An unknown node, state, effect or module named by an extension (with "did you mean")."""


# files being extended right now, innermost last (a cycle check across nested loads)
_CHAIN: list[Path] = []
# the lists :func:`recording_bases` hands out, each collecting every extended file
_RECORDERS: list[list[Path]] = []


@contextlib.contextmanager
def recording_bases() -> Iterator[list[Path]]:
    """Within the block, every file an ``extends:`` loads (at any depth) is appended to
    the list this yields: what a cache of the loaded model must watch besides the file."""
    seen: list[Path] = []
    _RECORDERS.append(seen)
    try:
        yield seen
    finally:
        _RECORDERS.remove(seen)


def _base(doc: Mapping[str, Any], file: str | None, load: Callable[[Path], Any]) -> Any:
    ref = doc.get(EXTENDS_KEY)
    if not isinstance(ref, str) or not ref.strip():
        raise ModelError(f"must name a file or a package resource (PACKAGE:NAME), got {ref!r}",
                         file=file, key_path=EXTENDS_KEY)
    base_dir = Path(file).parent if file else None
    try:
        path = resolve_model_path(ref, base_dir, error=ModelError)
    except ModelError as exc:  # an unknown package or resource: blame this file's key
        raise ModelError(exc.problem, file=file, key_path=EXTENDS_KEY) from None
    if not path.is_file():
        problem = ("is a symbolic link loop" if symlink_loop(path) else "does not exist" if not path.exists() else
                   "is a directory, not a file" if path.is_dir() else "is not a regular file")
        raise ModelError(f"the extended file {problem}: {path}", file=file, key_path=EXTENDS_KEY)
    path = path.resolve()
    if path in _CHAIN:
        names = " -> ".join(str(p) for p in _CHAIN[_CHAIN.index(path):] + [path])
        raise ModelError(f"forms a cycle: {names}", file=file, key_path=EXTENDS_KEY)
    for seen in _RECORDERS:
        seen.append(path)
    _CHAIN.append(path)
    try:
        return load(path)
    except ModelError as exc:
        raise ModelError(f"the extended model is invalid: {exc}", file=file, key_path=EXTENDS_KEY) from None
    finally:
        _CHAIN.pop()


def _names(value: Any, file: str | None, key: str) -> list[str]:
    """A list of names; one given twice is an error at its index (the second removal of a
    node or module found nothing left, and said it was unknown)."""
    if value is None:
        return []
    if not isinstance(value, list) or not all(isinstance(v, str) for v in value):
        raise ModelError("must be a list of names", file=file, key_path=key)
    for j, v in enumerate(value):
        if v in value[:j]:
            raise ModelError(f"'{v}' is listed twice (first at [{value.index(v)}])", file=file,
                             key_path=f"{key}[{j}]")
    return list(value)


def _add_state(nodes: list[dict[str, Any]], node: str, new: Any, like: str, file: str | None) -> None:
    key: list[object] = ["add_states", node]
    by_name = {n["name"]: n for n in nodes}
    if node not in by_name:
        raise UnknownNameInExtensionError("node", node, by_name, file=file, key_path=key)
    problem = name_problem(new)  # here, not at the merged document's nodes[i].states[j]
    if problem:
        raise ModelError(f"a new state {problem}", file=file, key_path=key + [str(new)])
    target = by_name[node]
    states = list(target["states"])
    if new in states:
        raise ModelError(f"node '{node}' already has a state '{new}'", file=file, key_path=key + [new])
    if like not in states:
        raise UnknownNameInExtensionError(f"state of node '{node}'", str(like), states, file=file, key_path=key + [new])
    k = states.index(like)
    cpt = np.array(target["cpt"], dtype=float)
    cpt = np.concatenate([cpt, cpt[..., k:k + 1]], axis=-1)
    target["cpt"] = (cpt / cpt.sum(axis=-1, keepdims=True)).tolist()
    target["states"] = states + [new]
    for child in nodes:
        parents = list(child.get("parents") or [])
        if node in parents:
            axis = parents.index(node)
            arr = np.array(child["cpt"], dtype=float)
            child["cpt"] = np.concatenate([arr, np.take(arr, [k], axis=axis)], axis=axis).tolist()


def extend_bayesnet_doc(doc: Mapping[str, Any], file: str | None, load: Callable[[Path], Any]) -> dict[str, Any]:
    """The document ``doc`` describes once its ``extends:`` base is applied; ``load`` reads
    and validates the base (a :class:`~bayesarb.bayesnet.BayesianNetwork`)."""
    base = _base(doc, file, load).to_dict()
    nodes: list[dict[str, Any]] = base["nodes"]
    effects: list[dict[str, Any]] = base.get("effects", [])
    removed = _names(doc.get("remove_nodes"), file, "remove_nodes")
    for name in removed:
        if name not in {n["name"] for n in nodes}:
            raise UnknownNameInExtensionError("node", name, [n["name"] for n in nodes], file=file, key_path="remove_nodes")
        nodes = [n for n in nodes if n["name"] != name]
        effects = [e for e in effects if e["node"] != name]
    for name in _names(doc.get("remove_effects"), file, "remove_effects"):
        if name not in {e["node"] for e in effects}:
            raise UnknownNameInExtensionError("effect node", name, [e["node"] for e in effects], file=file,
                                   key_path="remove_effects")
        effects = [e for e in effects if e["node"] != name]
    add_states = doc.get("add_states") or {}
    if not isinstance(add_states, Mapping):
        raise ModelError("must map node names to {new_state: like_state}", file=file, key_path="add_states")
    for node, mapping in add_states.items():
        if not isinstance(mapping, Mapping):
            raise ModelError("must map each new state to the existing state it behaves like", file=file,
                             key_path=["add_states", str(node)])
        for new, like in mapping.items():
            _add_state(nodes, str(node), new, str(like), file)
    raw_nodes = doc.get("nodes") or []
    if not isinstance(raw_nodes, list):
        raise ModelError("must be a list of nodes", file=file, key_path="nodes")
    for raw in raw_nodes:
        raw_name = raw.get("name") if isinstance(raw, Mapping) else None
        at = next((i for i, n in enumerate(nodes) if n["name"] == raw_name), None)
        if at is None:
            nodes.append(raw)
        else:
            nodes[at] = raw
    raw_effects = doc.get("effects") or []
    if not isinstance(raw_effects, list):
        raise ModelError("must be a list of effect nodes", file=file, key_path="effects")
    for n in nodes:  # a removed node still a parent: said at remove_nodes, not at the merged nodes[i]
        parents = n.get("parents") if isinstance(n, Mapping) else None
        gone = next((p for p in parents if p in removed), None) if isinstance(parents, list) else None
        if gone is not None:
            raise ModelError(f"node '{gone}' is removed, but node '{n.get('name')}' still has it as a parent: "
                             f"give '{n.get('name')}' anew under nodes without it, or keep '{gone}'", file=file,
                             key_path=f"remove_nodes[{removed.index(gone)}]")
    replaced = {e.get("node") for e in raw_effects if isinstance(e, Mapping)}
    effects = [e for e in effects if e["node"] not in replaced] + list(raw_effects)
    out: dict[str, Any] = {"name": doc.get("name", base["name"]), "nodes": nodes}
    if "description" in doc:
        out["description"] = doc["description"]
    temporal = doc.get("temporal", base.get("temporal"))
    if temporal is not None:
        out["temporal"] = temporal
    if effects:
        out["effects"] = effects
    return out


def _add_preconditions(modules: list[Any], spec: Any, file: str | None) -> list[Any]:
    """The base modules with ``add_preconditions`` applied: ``{MODULE: [PROP, ...]}``
    appends each listed proposition a module does not list already; the key ``"*"``
    stands for every base module (applied first, then the named ones)."""
    if spec is None:
        return modules
    if not isinstance(spec, Mapping):
        raise ModelError("must map module names (or \"*\" for every module) to lists of propositions",
                         file=file, key_path="add_preconditions")
    names = [m["name"] for m in modules]
    extra: dict[str, list[str]] = {n: [] for n in names}
    for key in sorted(spec, key=lambda k: k != EVERY_MODULE):  # "*" first
        props = _names(spec[key], file, f"add_preconditions.{key}")
        if key != EVERY_MODULE and key not in extra:
            raise UnknownNameInExtensionError("module", str(key), names, file=file, key_path=["add_preconditions", str(key)])
        for n in (names if key == EVERY_MODULE else [key]):
            extra[n] += props
    out = []
    for m in modules:
        pre = list(m.get("preconditions") or [])
        out.append({**m, "preconditions": pre + [p for i, p in enumerate(extra[m["name"]])
                                                  if p not in pre and p not in extra[m["name"]][:i]]})
    return out


def extend_behaviornet_doc(doc: Mapping[str, Any], file: str | None, load: Callable[[Path], Any]) -> dict[str, Any]:
    """The behavior network document ``doc`` describes once its base is applied; ``load``
    reads and validates the base (a :class:`~bayesarb.behaviornet.BehaviorNetworkSpec`)."""
    base = _base(doc, file, load).to_dict()
    modules: list[Any] = base["modules"]
    for name in _names(doc.get("remove_modules"), file, "remove_modules"):
        if name not in {m["name"] for m in modules}:
            raise UnknownNameInExtensionError("module", name, [m["name"] for m in modules], file=file,
                                   key_path="remove_modules")
        modules = [m for m in modules if m["name"] != name]
    modules = _add_preconditions(modules, doc.get("add_preconditions"), file)
    raw_modules = doc.get("modules") or []
    if not isinstance(raw_modules, list):
        raise ModelError("must be a list of modules", file=file, key_path="modules")
    for raw in raw_modules:
        raw_name = raw.get("name") if isinstance(raw, Mapping) else None
        at = next((i for i, m in enumerate(modules) if isinstance(m, Mapping) and m.get("name") == raw_name), None)
        if at is None:
            modules.append(raw)
        else:
            modules[at] = raw
    params = doc.get("parameters") or {}
    goals = doc.get("goals") or {}
    if isinstance(goals, list):  # the shorthand: strength 1 each
        goals = {g: 1.0 for g in goals}
    out: dict[str, Any] = {
        "name": doc.get("name", base["name"]),
        "parameters": {**base["parameters"], **params} if isinstance(params, Mapping) else params,
        "goals": {**base["goals"], **goals} if isinstance(goals, Mapping) else goals,
        "protected_goals": doc.get("protected_goals", base["protected_goals"]),
        "modules": modules,
    }
    if "description" in doc:
        out["description"] = doc["description"]
    return out
