"""Per-tick traces (``run --out``, ``compare --out``) as data for a Bayesian network:
the perception's evidence and the world's recorded ground truth, checked against the
network and grouped by evidence pattern into :class:`~bayesarb.bayesnet.EvidenceBatch`.

A trace argument may be a ``.jsonl`` file, a ``run --out`` folder (``trace.jsonl``) or a
``compare --out`` folder (``traces/*.jsonl``); any other folder is searched for
``*.jsonl`` files. A trace's seed comes from the ``summary.json`` beside it or from a
``<arm>-<seed>.jsonl`` file name.
"""

from __future__ import annotations

import json
import math
import os
import re
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from .bayesnet import ALL_NUMBERS, BayesianNetwork, EvidenceBatch, first_non_number
from .errors import InputError
from .fileio import regular_file

__all__ = ["TraceData", "read_traces", "trace_files", "TRUTH_KEY"]

#: the key of a trace row holding the ground truth; its ``states`` map situation nodes to
#: their true states (written by ``run --out DIR --truth``)
TRUTH_KEY = "truth"

_SEED_NAME = re.compile(r"-(\d+)\.jsonl$")


@dataclass
class TraceData:
    """Rows of traces for one network.

    ``learning`` groups hold truth as hard evidence plus the perception's evidence (a
    node with truth drops its soft evidence, a constant factor then); ``perception``
    groups hold the perception's evidence alone, row-aligned with ``truth``.
    """

    files: list[str]
    seeds: list[int]
    ticks: int
    learning: list[EvidenceBatch]
    perception: list[EvidenceBatch]
    truth: list[dict[str, np.ndarray]]  # per perception group: node -> true state index (-1: none)
    truth_nodes: list[str] = field(default_factory=list)


def trace_files(paths: Sequence[str | os.PathLike[str]]) -> list[Path]:
    """Expand trace arguments into ``.jsonl`` files (sorted within each folder). A file reached
    twice (the same argument twice, or a folder and a file in it) is bad input: its ticks
    would count twice."""
    out: list[Path] = []
    given: dict[Path, str] = {}  # each file's resolved path: the argument that gave it
    for raw in paths:
        p = Path(raw)
        if p.is_dir():
            if (p / "trace.jsonl").is_file():
                found = [p / "trace.jsonl"]
            elif (p / "traces").is_dir():
                found = sorted((p / "traces").glob("*.jsonl"))
            else:
                found = sorted(f for f in p.rglob("*.jsonl") if not f.name.endswith(".partial.jsonl")
                               and f.name != "trials.jsonl")
            if not found:
                raise InputError("the folder holds no trace (.jsonl) files", file=p)
        elif not p.exists():
            raise InputError("no such trace file or folder", file=p)
        else:
            regular_file(p)  # a FIFO or a device: said as such
            found = [p]
        for f in found:
            key = f.resolve()
            if key in given:
                raise InputError(f"is given twice (by {given[key]!r} and {str(raw)!r}): its ticks would count "
                                 "twice", file=f)
            given[key] = str(raw)
            out.append(f)
    return out


def _seed_of(path: Path) -> int | None:
    m = _SEED_NAME.search(path.name)
    if m:
        return int(m.group(1))
    summary = path.parent / "summary.json"
    if summary.is_file():
        try:
            seed = json.loads(summary.read_text(encoding="utf-8")).get("seed")
        except (OSError, ValueError, AttributeError):
            return None
        return int(seed) if isinstance(seed, int) else None
    return None


class _Rows:
    """Accumulates rows of one evidence pattern."""

    def __init__(self) -> None:
        self.hard: dict[str, list[int]] = {}
        self.soft: dict[str, list[Any]] = {}
        self.n = 0

    def add(self, hard: Mapping[str, int], soft: Mapping[str, Any]) -> None:
        if not self.n:
            self.hard = {k: [] for k in hard}
            self.soft = {k: [] for k in soft}
        for k, v in hard.items():
            self.hard[k].append(v)
        for k, v in soft.items():
            self.soft[k].append(v)
        self.n += 1

    def batch(self) -> EvidenceBatch:
        return EvidenceBatch({k: np.array(v, dtype=np.int64) for k, v in self.hard.items()},
                             {k: np.array(v, dtype=float) for k, v in self.soft.items()}, self.n)


def read_traces(model: BayesianNetwork, paths: Sequence[str | os.PathLike[str]], *,
                need_truth: bool = True) -> TraceData:
    """Read, check and group trace rows for ``model``.

    Exits (``InputError``) on: no files or no rows; a row that is not JSON or has no
    evidence; a trace recorded with another network (its posteriors name other nodes, or
    its evidence or truth names states or sizes the network does not have); and, with
    ``need_truth``, traces that record no ground truth at all.
    """
    files = trace_files(paths)
    if not files:
        raise InputError("no trace files given")
    nodes = set(model.node_names)
    expected_nodes = sorted(nodes)
    learning: dict[tuple[tuple[str, ...], tuple[str, ...]], _Rows] = {}
    perception: dict[tuple[tuple[str, ...], tuple[str, ...]], tuple[_Rows, dict[str, list[int]]]] = {}
    truth_nodes: set[str] = set()
    seeds: list[int] = []
    ticks = 0
    state_index = {n.name: {s: i for i, s in enumerate(n.states)} for n in model.nodes}
    cards = {n.name: n.cardinality for n in model.nodes}
    for path in files:
        seed = _seed_of(path)
        if seed is not None:
            seeds.append(seed)
        regular_file(path)  # a FIFO among a folder's files would block
        try:
            fh = open(path, encoding="utf-8")
        except OSError as exc:
            raise InputError(f"cannot read: {exc.strerror or exc}", file=path) from None
        with fh:
            for line_no, line in _lines(fh, path):
                if not line.strip():
                    continue
                where = f"{path}:{line_no}"
                try:
                    row = json.loads(line)
                except ValueError as exc:
                    raise InputError(f"{where}: not a JSON trace row ({exc})") from None
                if not isinstance(row, dict) or not isinstance(row.get("evidence"), dict):
                    raise InputError(f"{where}: a trace row needs an 'evidence' mapping "
                                     "(write traces with 'bayesarb run --out' or 'compare --out')")
                post = row.get("posteriors")
                if isinstance(post, dict) and set(post) != nodes:
                    raise InputError(
                        f"{where}: posteriors: the trace was recorded with a network of nodes "
                        f"{sorted(post)[:6]}{'...' if len(post) > 6 else ''}, not the network "
                        f"'{model.name}' ({model.source or 'given'}) with nodes {expected_nodes[:6]}...: "
                        "traces from another network")
                ev = row["evidence"]
                hard: dict[str, int] = {}
                soft: dict[str, Any] = {}
                for name, state in _mapping(ev.get("hard"), f"{where}: evidence.hard", "nodes to states").items():
                    if name not in nodes:
                        continue  # the perception observes more than this network models
                    idx = state_index[name].get(state) if isinstance(state, str) else None
                    if idx is None:
                        raise InputError(f"{where}: evidence.hard.{name}: state {state!r} is not a state of "
                                         f"node '{name}' {list(model.node(name).states)}: traces from another network?")
                    hard[name] = idx
                for name, vec in _mapping(ev.get("soft"), f"{where}: evidence.soft", "nodes to likelihoods").items():
                    if name not in nodes:
                        continue
                    if not isinstance(vec, list) or len(vec) != cards[name]:
                        raise InputError(f"{where}: evidence.soft.{name}: expected {cards[name]} likelihoods "
                                         f"(the states {list(model.node(name).states)}), got {vec!r}: "
                                         "traces from another network?")
                    if (first_non_number(vec) is not ALL_NUMBERS or not all(math.isfinite(v) and v >= 0 for v in vec)
                            or not any(v > 0 for v in vec)):
                        raise InputError(f"{where}: evidence.soft.{name}: likelihoods must be finite numbers >= 0, "
                                         f"not all zero, got {vec!r}")
                    if min(vec) == max(vec) and vec[0] > 0:
                        continue  # a constant likelihood is no evidence (the perception's "nothing seen")
                    soft[name] = vec
                truth_raw = row.get(TRUTH_KEY)
                truth: dict[str, int] = {}
                if truth_raw is not None:
                    for name, state in _truth_states(truth_raw, where).items():
                        if name not in nodes:
                            raise InputError(f"{where}: {TRUTH_KEY}.{name}: the network '{model.name}' has no node "
                                             f"'{name}': traces from another network?")
                        if state is None:
                            continue
                        idx = state_index[name].get(state) if isinstance(state, str) else None
                        if idx is None:
                            raise InputError(f"{where}: {TRUTH_KEY}.{name}: state {state!r} is not a state of node "
                                             f"'{name}' {list(model.node(name).states)}")
                        truth[name] = idx
                truth_nodes.update(truth)
                # learning: truth is hard evidence and replaces the node's soft evidence
                l_hard = dict(hard)
                l_hard.update(truth)
                l_soft = {k: v for k, v in soft.items() if k not in l_hard}
                key = (tuple(sorted(l_hard)), tuple(sorted(l_soft)))
                learning.setdefault(key, _Rows()).add({k: l_hard[k] for k in key[0]}, {k: l_soft[k] for k in key[1]})
                pkey = (tuple(sorted(hard)), tuple(sorted(soft)))
                rows, tr = perception.setdefault(pkey, (_Rows(), {}))
                rows.add({k: hard[k] for k in pkey[0]}, {k: soft[k] for k in pkey[1]})
                for name in truth_nodes:
                    tr.setdefault(name, [-1] * (rows.n - 1))
                for name, col in tr.items():
                    col.append(truth.get(name, -1))
                ticks += 1
    if ticks == 0:
        raise InputError("the traces hold no rows: " + ", ".join(map(str, files[:5])))
    if need_truth and not truth_nodes:
        raise InputError(
            f"no row of the {len(files)} trace file(s) records the ground truth ('{TRUTH_KEY}'): "
            "record traces with 'bayesarb run --out DIR --truth' (or 'compare --out DIR --truth')",
            file=files[0] if len(files) == 1 else None)
    p_groups, p_truth = [], []
    for rows, tr in perception.values():
        p_groups.append(rows.batch())
        p_truth.append({k: np.array(v + [-1] * (rows.n - len(v)), dtype=np.int64) for k, v in tr.items()})
    return TraceData(files=[str(f) for f in files], seeds=sorted(set(seeds)), ticks=ticks,
                     learning=[r.batch() for r in learning.values()], perception=p_groups, truth=p_truth,
                     truth_nodes=sorted(truth_nodes, key=model.index.__getitem__))


def _lines(fh: Any, path: Path) -> Any:
    """``enumerate(fh, 1)``, with a byte that is not UTF-8 bad input naming the file."""
    try:
        yield from enumerate(fh, 1)
    except UnicodeDecodeError as exc:
        raise InputError(f"not UTF-8 text ({exc.reason}): not a trace written by bayesarb", file=path) from None


def _mapping(raw: Any, where: str, what: str) -> dict[str, Any]:
    """A part of a trace row that maps names to values (absent or null: empty); anything
    else is bad input naming ``where`` (a row written by hand or by another program)."""
    if raw is None:
        return {}
    if not isinstance(raw, dict):
        raise InputError(f"{where}: must map {what}, got {json.dumps(raw)[:80]}: not a trace written by bayesarb")
    return raw


def _truth_states(raw: Any, where: str) -> dict[str, Any]:
    """The ``{node: state}`` part of a row's truth record (``truth.states``)."""
    record = _mapping(raw, f"{where}: {TRUTH_KEY}", "'states' (and the nearest bodies)")
    return dict(_mapping(record.get("states"), f"{where}: {TRUTH_KEY}.states", "nodes to their true states"))
