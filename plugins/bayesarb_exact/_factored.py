"""The compiled path's outer structure: split the network polynomial of one evidence
pattern into independent factors, so the circuit only covers the part of the network
where evidence actually interacts.

Let ``R`` be the evidence nodes and their ancestors. Every other node is *barren*: its
CPT sums to one in the network polynomial, so it does not change P(evidence) or any
posterior in ``R`` (barren-node pruning). Conditioning on hard evidence cuts the hard
nodes out of ``R``'s moral graph; what is left falls into connected components, which
are independent given the evidence, so f = P(evidence) is the product of one factor per
component (and of the hard nodes' own CPT entries):

* a component that is one root ``r`` with soft evidence contributes ``λ_r · p_r`` and its
  posterior is ``λ_r ∘ p_r`` normalised (no circuit at all);
* every other component goes into one compiled circuit (:mod:`._circuit`) on the
  sub-network of those components (its *core*), which returns their marginals;
* a barren node's posterior is then read *downward*, in topological order, from its
  parents' posteriors: ``P(v | e) = Σ_pa P(v | pa) Π_p P(p | e)``. That product is exact
  when the parents depend on disjoint sources (components, and barren nodes themselves),
  which the compiler checks; a hard-evidence parent selects its slice of the CPT.

A pattern this does not fit (a hard-evidence node with a non-hard parent or a non-barren
child, a barren node whose parents share a source, no soft evidence) raises
:class:`NotFactored`, and the plain circuit answers it.

Arrays are batch-last like the circuit's: ``(rows,)`` for one query, ``(rows, n)`` for n.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Collection, Sequence
from typing import Any

import numpy as np

from bayesarb.bayesnet import BayesianNetwork

from ._circuit import Circuit, TooLarge, compile_circuit
from ._junction import Structure

__all__ = ["Factored", "NotFactored", "compile_factored"]


#: Divisors are at least this (a P(evidence) this small goes to the junction tree anyway).
_FLOOR = 1e-300


class NotFactored(Exception):
    """The pattern does not split; the plain circuit answers it."""


class _Step:
    """One barren node read downward from its parents' posteriors."""

    def __init__(self, rows: tuple[int, int], parents: list[tuple[int, int]], table: np.ndarray,
                 hard: list[tuple[int, int]]) -> None:
        self.rows = rows  # the node's rows in the output buffer
        self.parents = parents  # non-hard parents' rows, in the table's order
        self.k_index = _kron_index(parents)  # gather rows for their Kronecker product (one query)
        self.table = table  # (hard tuples, parents' joint states, k)
        self.hard = hard  # (position in the plan's hard states, stride)
        self.table_t = np.ascontiguousarray(table[0].T) if not hard else None  # (k, joint) for batches
        # with hard parents (batches): every hard tuple's table at once, (tuples × k, joint);
        # one matmul gives each row every tuple's answer, and its own tuple's is picked
        self.table_all = np.ascontiguousarray(table.transpose(0, 2, 1).reshape(-1, table.shape[1])) if hard else None
        # many parents (batches): the joint split in two halves A, B; the table as
        # (A × k, B), so that a row's posterior is Σ_A x_A ∘ (table · x_B)
        self.split = 0
        self.split_table = np.zeros((0, 0))
        if not hard and len(parents) >= 4:
            self.split = len(parents) // 2
            na = int(np.prod([b - a for a, b in parents[:self.split]]))
            k = table.shape[2]
            self.split_table = np.ascontiguousarray(
                table[0].reshape(na, -1, k).transpose(0, 2, 1).reshape(na * k, -1))


#: A level's tables (one per tuple of its hard parents' states, block diagonal) hold at
#: most this many entries; a step that would make them larger starts a new level.
_LEVEL_ENTRIES = 2**16


class _Level:
    """Consecutive steps of which none reads another's rows, as one query evaluates
    them: one gather for all their parents' Kronecker products (a step with fewer
    parents gathers the constant 1 in its place), one matrix product with their tables
    side by side, per tuple of the hard parents' states."""

    def __init__(self, steps: list[_Step], hard_cards: dict[int, int], one: int) -> None:
        self.rows = (steps[0].rows[0], steps[-1].rows[1])
        depth = max(1, max(len(s.parents) for s in steps))
        blocks = []
        for s in steps:
            if s.k_index is not None:
                idx = s.k_index
            elif s.parents:
                idx = np.arange(*s.parents[0])[None]
            else:
                idx = np.full((1, 1), one)
            blocks.append(np.vstack([idx, np.full((depth - idx.shape[0], idx.shape[1]), one)]))
        self.index = np.ascontiguousarray(np.hstack(blocks))
        positions = sorted({p for s in steps for p, _ in s.hard})
        cards = [hard_cards[p] for p in positions]
        strides = np.cumprod([1] + cards[::-1])[:-1][::-1].tolist() if cards else []
        self.hard = list(zip(positions, strides))
        # one table per tuple of hard states, picked by a list index
        self.tables = list(_level_table(steps, positions, cards, self.index.shape[1], self.rows[1] - self.rows[0]))
        # one step of many parents: the Kronecker products of the two halves A, B of its
        # parents only, and its rows as x_A @ (split table @ x_B) (see _Step)
        self.halves: tuple[np.ndarray, np.ndarray, int] | None = None
        if len(steps) == 1 and steps[0].split:
            s = steps[0]
            ka, kb = _kron_index(s.parents[:s.split]), _kron_index(s.parents[s.split:])
            if ka is not None and kb is not None:
                self.halves = (ka, kb, ka.shape[1])
                self.split_table = s.split_table


def _level_table(steps: list[_Step], positions: list[int], cards: list[int], joint: int, k: int) -> np.ndarray:
    table = np.zeros((int(np.prod(cards, dtype=np.int64)), joint, k))
    for i, combo in enumerate(np.ndindex(*cards)):
        at = dict(zip(positions, combo))
        j = c = 0
        for s in steps:
            t = s.table[sum(at[p] * stride for p, stride in s.hard)]
            table[i, j:j + t.shape[0], c:c + t.shape[1]] = t
            j, c = j + t.shape[0], c + t.shape[1]
    table.setflags(write=False)
    return table


def _levels(steps: list[_Step], hard_cards: dict[int, int], one: int) -> list[_Level]:
    """The steps grouped into :class:`_Level` s, in order."""
    levels: list[_Level] = []
    group: list[_Step] = []
    for s in steps:
        if group:
            lo, hi = group[0].rows[0], group[-1].rows[1]
            reads = any(a < hi and b > lo for a, b in s.parents)
            trial = group + [s]
            positions = {p for t in trial for p, _ in t.hard}
            size = int(np.prod([hard_cards[p] for p in positions], dtype=np.int64)) \
                * sum(t.table.shape[1] for t in trial) * (s.rows[1] - lo)
            if reads or size > _LEVEL_ENTRIES:
                levels.append(_Level(group, hard_cards, one))
                group = []
        group.append(s)
    if group:
        levels.append(_Level(group, hard_cards, one))
    return levels


def _kron(out: np.ndarray, parents: list[tuple[int, int]], tail: tuple[int, ...]) -> np.ndarray:
    """The rows' Kronecker product of the parents' posteriors, factor by factor."""
    x = None
    for a, b in parents:
        y = out[a:b]
        x = y if x is None else (x[:, None] * y[None]).reshape((-1,) + tail)
    return np.ones((1,) + tail) if x is None else x


def _rows_or_slice(rows: np.ndarray) -> Any:
    """Rows to gather, as a slice (a view, no copy) when they are consecutive."""
    if rows.size and np.array_equal(rows, np.arange(rows[0], rows[0] + rows.size)):
        return slice(int(rows[0]), int(rows[0]) + rows.size)
    return rows


def _kron_index(parents: list[tuple[int, int]]) -> np.ndarray | None:
    if len(parents) < 2:
        return None
    cards = [b - a for a, b in parents]
    grid = np.indices(cards).reshape(len(cards), -1)
    return np.ascontiguousarray(np.stack([a + grid[j] for j, (a, _) in enumerate(parents)]))


class Factored:
    """The compiled plan of one evidence pattern: closed-form roots, one core circuit,
    and the downward reads of the barren nodes (built by :func:`compile_factored`)."""

    normalised = True

    def __init__(self) -> None:
        self.n_rows = 0
        self.node_rows: list[tuple[int, int, int]] = []  # (node id, first row, end row)
        self.lam_rows: list[tuple[int, int, int]] = []
        # closed-form roots: λ rows gathered, their priors, segment starts, output rows
        self.root_lam: Any = None  # rows (or a slice) of the λ buffer
        self.root_prior = np.zeros(0)
        self.root_prior_col = np.zeros((0, 1))
        self.root_k = 0  # their common cardinality, if they have one
        self.root_starts = np.zeros(0, dtype=np.intp)
        self.root_repeat = np.zeros(0, dtype=np.intp)
        self.root_out: slice = slice(0, 0)
        self.core: Circuit | None = None
        # constant posteriors (barren nodes that depend on no evidence)
        self.const_out: slice = slice(0, 0)
        self.const_val = np.zeros(0)
        self.const_col = np.zeros((0, 1))
        self.core_src: Any = np.zeros(0, dtype=np.intp)  # rows (or a slice) of the core's output
        self.core_out: slice = slice(0, 0)
        self.core_tables: list[Any] | None = None
        # hard nodes' own CPT entries, each (flat CPT, [(position, stride)])
        self.hard_terms: list[tuple[list[float], list[tuple[int, int]]]] = []
        # the same for batches, all at once: entry [offset + strides · states] of the
        # concatenated CPTs, one row per hard node
        self.hard_flat = np.zeros(0)
        self.hard_offset = np.zeros((0, 1), dtype=np.intp)
        self.hard_strides = np.zeros((0, 0), dtype=np.intp)
        self.steps: list[_Step] = []
        self.levels: list[_Level] = []  # the steps as one query evaluates them
        self.info: dict[str, Any] = {}

    def evaluate(self, lam: np.ndarray, states: Sequence[Any] | np.ndarray) -> tuple[np.ndarray, Any]:
        """Posteriors ``(n_rows, ...)`` (already normalised) and f = P(evidence) for the λ
        buffer ``lam`` and the hard-evidence state indices ``states`` (ints for one
        query, an int array ``(hard nodes, n)`` for a batch)."""
        tail = lam.shape[1:]
        out = np.empty((self.n_rows + 1,) + tail)  # the last row: the constant 1 levels gather
        f: Any = 1.0
        if self.const_val.size:
            out[self.const_out] = self.const_col if tail else self.const_val
        if self.root_lam is not None:
            x = lam[self.root_lam] * (self.root_prior if not tail else self.root_prior_col)
            if self.root_k:  # one cardinality: a (roots, k) view
                x = x.reshape((-1, self.root_k) + tail)
                sums = x.sum(axis=1, keepdims=True)
                # one query's f as a float (multiplied in numpy's order); f > 0 means no
                # sum is zero, and an f too small for the caller is never read anyway
                f = sums.prod(axis=0)[0] if tail else math.prod(sums.ravel().tolist())
                safe = sums if not tail and f > 0.0 else np.maximum(sums, _FLOOR)
                np.divide(x, safe, out=out[self.root_out].reshape(x.shape))
            else:
                sums = np.add.reduceat(x, self.root_starts, axis=0)
                np.divide(x, np.repeat(np.maximum(sums, _FLOOR), self.root_repeat, axis=0), out=out[self.root_out])
                f = sums.prod(axis=0)
        if self.core is not None:
            assert self.core_tables is not None
            fc: np.ndarray | float  # (n,) for a batch, a float for one query
            u, fc = self.core.run(lam, self.core_tables)
            if not tail:
                fc = float(fc)  # one query's P(evidence) stays a float
            np.divide(u[self.core_src], max(fc, _FLOOR) if not tail else np.maximum(fc, _FLOOR),
                      out=out[self.core_out])
            f = f * fc
        if tail and self.hard_terms:  # states: (hard nodes, n)
            f = f * self.hard_flat[self.hard_strides @ states + self.hard_offset].prod(axis=0)
        else:
            for flat, where in self.hard_terms:
                idx: Any = 0
                for p, stride in where:
                    idx = idx + states[p] * stride
                f = f * flat[idx]
        if not tail:
            out[self.n_rows] = 1.0
            for lv in self.levels:
                if lv.halves is not None:
                    ka, kb, na = lv.halves
                    np.matmul(out[ka].prod(axis=0), (lv.split_table @ out[kb].prod(axis=0)).reshape(na, -1),
                              out=out[lv.rows[0]:lv.rows[1]])
                    continue
                h = 0
                for p, stride in lv.hard:
                    h += states[p] * stride
                np.matmul(out[lv.index].prod(axis=0), lv.tables[h], out=out[lv.rows[0]:lv.rows[1]])
            return out, f
        for s in self.steps:
            if s.split:  # two half products; the second meets the table in one matmul
                xa, xb = _kron(out, s.parents[:s.split], tail), _kron(out, s.parents[s.split:], tail)
                y = (s.split_table @ xb).reshape((xa.shape[0], -1) + tail)
                y *= xa[:, None]
                y.sum(axis=0, out=out[s.rows[0]:s.rows[1]])
                continue
            x = _kron(out, s.parents, tail)
            if s.table_t is not None:
                np.matmul(s.table_t, x, out=out[s.rows[0]:s.rows[1]])
            else:
                hs: Any = 0  # each row's hard-evidence tuple
                for p, stride in s.hard:
                    hs = hs + states[p] * stride
                y = (s.table_all @ x).reshape((s.table.shape[0], -1) + tail)
                out[s.rows[0]:s.rows[1]] = y[hs, :, np.arange(tail[0])].T  # each row's own tuple
        return out, f


def compile_factored(model: BayesianNetwork, trees: Callable[[BayesianNetwork], list[Structure]],
                     hard: Sequence[int], soft: Sequence[int], limit: int, batch: int = 1,
                     reads: Collection[int] | None = None) -> Factored:
    """The factored plan for hard evidence on ``hard`` and soft evidence on ``soft``
    (node ids; the λ buffer stacks them in that order), for evaluations of ``rows`` rows
    at a time (see :func:`compile_circuit`). ``trees(sub)`` gives the junction trees a
    core sub-network's circuit may be compiled on. With ``reads`` the plan gives the
    posteriors of those nodes (and of the closed-form roots, one operation for all):
    the core circuit reads only the ones it holds and those that a downward read
    needs, and only the barren nodes that ``reads`` needs are read downward.

    Raises :class:`NotFactored` when the pattern does not split as described in the
    module docstring, :class:`TooLarge` when the core's circuit exceeds ``limit``.
    """
    nodes = model.nodes
    idx = model.index
    parents = [[idx[p] for p in n.parents] for n in nodes]
    children: list[list[int]] = [[] for _ in nodes]
    for v, ps in enumerate(parents):
        for p in ps:
            children[p].append(v)
    hard_set, soft_set = set(hard), set(soft)
    if not soft_set:
        raise NotFactored("no soft evidence")
    relevant: set[int] = set()
    stack = list(hard_set | soft_set)
    while stack:
        v = stack.pop()
        if v not in relevant:
            relevant.add(v)
            stack.extend(parents[v])
    for h in hard_set:
        if any(p not in hard_set for p in parents[h]) or any(c in relevant and c not in hard_set
                                                              for c in children[h]):
            raise NotFactored(f"hard evidence on '{nodes[h].name}' is inside a component")
    # components of the relevant, non-hard nodes' moral graph
    inner = sorted(relevant - hard_set)
    comp = {v: v for v in inner}

    def find(v: int) -> int:
        while comp[v] != v:
            comp[v] = comp[comp[v]]
            v = comp[v]
        return v

    for v in inner:
        fam = [p for p in parents[v] if p not in hard_set] + [v]
        for a in fam[1:]:
            ra, rb = find(fam[0]), find(a)
            if ra != rb:
                comp[ra] = rb
    members: dict[int, list[int]] = {}
    for v in inner:
        members.setdefault(find(v), []).append(v)
    trivial = [v for v in inner if len(members[find(v)]) == 1 and not parents[v]]
    core = sorted(set(inner) - set(trivial))
    # sources: which independent pieces each node's posterior depends on
    src: dict[int, frozenset[Any]] = {h: frozenset() for h in hard_set}
    for v in inner:
        src[v] = frozenset([("c", find(v))])
    order = [idx[name] for name in model.topological_order]
    barren = [v for v in order if v not in relevant]
    for v in barren:
        seen: set[Any] = set()
        for p in parents[v]:
            if src[p] & seen:
                raise NotFactored(f"the parents of '{nodes[v].name}' are not independent given the evidence")
            seen |= src[p]
        src[v] = frozenset(seen | {("b", v)})

    # the nodes whose posteriors the plan computes: those asked for, and the parents of
    # every barren node among them, in turn
    needed = set(range(len(nodes))) if reads is None else set(reads)
    for v in reversed(barren):
        if v in needed:
            needed.update(parents[v])
    fac = Factored()
    lam_at: dict[int, int] = {}
    row = 0
    for v in tuple(hard) + tuple(soft):
        lam_at[v] = row
        row += nodes[v].cardinality
    fac.lam_rows = [(v, lam_at[v], lam_at[v] + nodes[v].cardinality) for v in tuple(hard) + tuple(soft)]
    rows: dict[int, tuple[int, int]] = {}
    at = 0

    def place(v: int) -> tuple[int, int]:
        nonlocal at
        rows[v] = (at, at + nodes[v].cardinality)
        at += nodes[v].cardinality
        return rows[v]

    if trivial:
        first = at
        fac.root_lam = _rows_or_slice(
            np.concatenate([np.arange(lam_at[v], lam_at[v] + nodes[v].cardinality) for v in trivial]))
        fac.root_prior = np.concatenate([nodes[v].cpt for v in trivial]).astype(float)
        fac.root_prior_col = np.ascontiguousarray(fac.root_prior[:, None])
        ks = {nodes[v].cardinality for v in trivial}
        fac.root_k = ks.pop() if len(ks) == 1 else 0
        for v in trivial:
            place(v)
        fac.root_starts = np.array([rows[v][0] - first for v in trivial], dtype=np.intp)
        fac.root_repeat = np.array([nodes[v].cardinality for v in trivial], dtype=np.intp)
        fac.root_out = slice(first, at)
    if core:
        sub_index = {v: i for i, v in enumerate(core)}
        sub = BayesianNetwork([nodes[v] for v in core], name=f"{model.name} (core)", source=model.source)
        sub_soft = [v for v in soft if v in sub_index]
        # the core reads its λ straight from the plan's buffer
        circ = compile_circuit(trees(sub), [sub_index[v] for v in sub_soft], limit, batch=batch,
                               reads=None if reads is None else [sub_index[v] for v in core if v in needed],
                               lam_at={sub_index[v]: lam_at[v] for v in sub_soft})
        fac.core = circ
        fac.core_tables = circ.bind(())
        first = at
        crow = {v: (a, b) for v, a, b in circ.node_rows}
        src_rows: list[int] = []
        read = [v for v in core if sub_index[v] in crow]
        for v in sorted(read, key=lambda v: crow[sub_index[v]]):  # in the core's order: often one slice
            place(v)
            a, b = crow[sub_index[v]]
            src_rows.extend(range(a, b))
        fac.core_src = _rows_or_slice(np.array(src_rows, dtype=np.intp))
        fac.core_out = slice(first, at)
    hard_pos = {v: i for i, v in enumerate(hard)}
    for h in hard:
        cards = [nodes[p].cardinality for p in parents[h]] + [nodes[h].cardinality]
        strides = np.cumprod([1] + cards[::-1])[:-1][::-1]
        fac.hard_terms.append((np.asarray(nodes[h].cpt, dtype=float).reshape(-1).tolist(),  # floats: one query's
                               [(hard_pos[p], int(s)) for p, s in zip(parents[h] + [h], strides)]))
    if fac.hard_terms:
        fac.hard_flat = np.concatenate([np.array(flat) for flat, _ in fac.hard_terms])
        fac.hard_offset = np.cumsum([0] + [len(flat) for flat, _ in fac.hard_terms[:-1]]).astype(np.intp)[:, None]
        fac.hard_strides = np.zeros((len(hard), len(hard)), dtype=np.intp)
        for i, (_, where) in enumerate(fac.hard_terms):
            for p, stride in where:
                fac.hard_strides[i, p] = stride
    # a barren node that depends on no component and no hard evidence has a constant
    # posterior (the prior's, propagated): computed here, and folded into its children's
    # tables
    const: dict[int, np.ndarray] = {}
    for v in barren:
        if v not in needed:
            continue
        ps = parents[v]
        if all(p in const for p in ps):
            t = np.asarray(nodes[v].cpt, dtype=float)
            for p in ps:  # the first axis is always the next parent's
                t = np.tensordot(const[p], t, axes=(0, 0))
            const[v] = t
    if const:
        first = at
        for v in const:
            place(v)
        fac.const_out = slice(first, at)
        fac.const_val = np.concatenate(list(const.values()))
        fac.const_val.setflags(write=False)
        fac.const_col = np.ascontiguousarray(fac.const_val[:, None])
    # the other barren nodes, grouped by their (non-constant) parents: a group is one
    # step, its tables side by side
    groups: dict[tuple[tuple[int, ...], tuple[int, ...]], list[tuple[int, np.ndarray]]] = {}
    for v in barren:
        ps = parents[v]
        if v in const or v not in needed:
            continue
        hp = tuple(p for p in ps if p in hard_set)
        sp = tuple(p for p in ps if p not in hard_set and p not in const)
        t = np.asarray(nodes[v].cpt, dtype=float)
        for p in ps:  # fold the constant parents in; the axes left keep the parents' order
            if p in const:
                t = np.tensordot(const[p], t, axes=(0, [q for q in ps if q not in const or q == p].index(p)))
        left = [q for q in ps if q not in const]
        t = np.transpose(t, [left.index(p) for p in hp] + [left.index(p) for p in sp] + [len(left)])
        hsize = int(np.prod([nodes[p].cardinality for p in hp], dtype=np.int64))
        groups.setdefault((hp, sp), []).append((v, t.reshape(hsize, -1, nodes[v].cardinality)))
    for (hp, sp), group in groups.items():
        first = at
        for v, _ in group:
            place(v)
        t = np.ascontiguousarray(np.concatenate([t for _, t in group], axis=2))
        t.setflags(write=False)
        hcards = [nodes[p].cardinality for p in hp]
        hstrides = np.cumprod([1] + hcards[::-1])[:-1][::-1].tolist() if hp else []
        fac.steps.append(_Step((first, at), [rows[p] for p in sp], t,
                               [(hard_pos[p], int(s)) for p, s in zip(hp, hstrides)]))
    fac.n_rows = at
    fac.levels = _levels(fac.steps, {hard_pos[h]: nodes[h].cardinality for h in hard}, at)
    fac.node_rows = [(v, a, b) for v, (a, b) in rows.items()]
    core_info = fac.core.info if fac.core is not None else {}
    fac.info = {"closed_form_roots": len(trivial), "core_nodes": len(core), "constant_nodes": len(const),
                "downward_nodes": len(fac.steps),
                "cliques": core_info.get("cliques", 0),
                "table_entries": core_info.get("table_entries", 0) + sum(s.table.size for s in fac.steps),
                "array_ops": core_info.get("array_ops", 0) + 4 * bool(trivial) + bool(const) + 3 * len(fac.levels)}
    if fac.info["table_entries"] > limit:
        raise TooLarge(f"the factored plan holds more than {limit} table entries")
    return fac

