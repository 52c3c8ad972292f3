"""The compiled path: the network polynomial of one evidence pattern as a jointree
arithmetic circuit, evaluated forward (the polynomial's value, P(evidence)) and
backward (its partial derivatives, hence every marginal) in a few dense array
operations.

The network polynomial (Darwiche 2003) is

    f(λ) = Σ_x  Π_v θ(x_v | x_parents(v))  Π_e λ_e(x_e),

with one indicator vector λ_e per evidence node (one-hot for hard evidence, the
likelihood for soft evidence; λ ≡ 1 on the other nodes). f is P(evidence), and since f
is multilinear, λ_e(x) ∂f/∂λ_e(x) = P(e = x, evidence) for an evidence node, and the
derivative with respect to a hidden node's indicator gives its joint likewise.

The circuit factors f along the engine's junction tree, re-rooted per pattern at a
clique holding evidence. A clique is *dynamic* when its subtree holds evidence; every
other clique hangs off a dynamic one in a constant subtree, which is folded at compile
time into its host's constant tables. A dynamic clique ``c`` with separator ``S`` to
its parent has a dynamic factor ``D_c`` over ``Q_c`` (the product of the λ of the
evidence nodes homed there and the messages of its dynamic children), and

* forward:  μ_c = W_c @ D_c,  W_c[S, Q] the clique's constants summed over the rest
  (at the root, S is empty and W_root @ D_root is f itself);
* backward: G_c = ∂f/∂D_c = W_cᵀ @ ν_c, with ν_c = ∂f/∂μ_c from the parent; then
  B_c = G_c ∘ D_c is the joint P(Q_c, evidence), whose 0/1 row sums (one matmul) give
  the marginals of the nodes of Q_c and, per dynamic child k, μ_k ∘ ν_k, from which
  ν_k = (μ_k ∘ ν_k) / μ_k (a ratio of zero is zero: μ_k is a factor of B_c);
* nodes that no Q holds (hidden ones inside a clique or a constant subtree) are read
  from Z_c = ν_c ⊗ D_c, the clique's joint over S ∪ Q, by one more matmul with their
  compile-time tables.

Everything is batch-last (``(..., n)`` for n evidence rows), so one plan serves single
queries and batches alike.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Collection, Mapping, Sequence
from typing import Any

import numpy as np

from ._junction import Structure, Vars

__all__ = ["Circuit", "compile_circuit"]

#: Largest number of distinct variables in one compile-time contraction (np.einsum's
#: limit); a pattern that needs more is left to the junction tree.
_MAX_LABELS = 52
#: A message entry below this is treated as this when dividing (see ``run``).
_FLOOR = 1e-300
#: A dynamic child's separator with at most this many entries is read by the clique's
#: row matmul; a larger one is summed out of B (one reduction, no table).
_SEP_ROWS = 8
#: At most this many cliques are tried as the circuit's root.
_ROOTS = 40
#: One array operation costs about as much as this many table entries (numpy's call
#: overhead against the arithmetic): the measure by which circuits are compared.
OP_ENTRIES = 4000
#: One element gathered for a λ product counts as this many table entries.
_GATHER = 5
#: Tables are kept for this many tuples of hard-evidence states per circuit.
BOUND = 256


class TooLarge(Exception):
    """The pattern's circuit exceeds a limit; the junction tree answers instead."""


def _contract(factors: Sequence[tuple[np.ndarray, Vars]], out: Sequence[int]) -> np.ndarray:
    """Multiply constant factors and sum to the axes ``out`` (labels may repeat a
    variable only through :func:`_matrix`)."""
    labels: dict[int, int] = {}
    ops: list[Any] = []
    for arr, vs in factors:
        for v in vs:
            labels.setdefault(v, len(labels))
        ops += [arr, [labels[v] for v in vs]]
    for v in out:
        labels.setdefault(v, len(labels))
    if len(labels) > _MAX_LABELS:
        raise TooLarge(f"a contraction over {len(labels)} variables")
    ops.append([labels[v] for v in out])
    # the contraction order depends only on the labels and shapes: found once, reused
    # for every tuple of hard-evidence states
    key = tuple(tuple(o) if isinstance(o, list) else o.shape for o in ops)
    path = _PATHS.get(key)
    if path is None:
        path = np.einsum_path(*ops, optimize="greedy")[0]
        if len(_PATHS) >= 4096:
            _PATHS.clear()
        _PATHS[key] = path
    return np.einsum(*ops, optimize=path)


_PATHS: dict[tuple[Any, ...], list[Any]] = {}


def _matrix(st: Structure, factors: Sequence[tuple[np.ndarray, Vars]], rows: Vars, cols: Vars,
            sel: Vars = ()) -> np.ndarray:
    """The ``(|rows|, |cols|)`` matrix of the factors' product summed to rows × cols;
    a variable in both is matched (zero where the two disagree). The hard-evidence
    variables ``sel`` stay as leading axes, one slice per observed state."""
    shared = [v for v in rows if v in cols]
    prime = {v: -1 - v for v in shared}
    extra = [(np.eye(st.cards[v]), (v, prime[v])) for v in shared]
    out = tuple(sel) + tuple(rows) + tuple(prime.get(v, v) for v in cols)
    t = _contract(list(factors) + extra, out)
    lead = tuple(st.cards[v] for v in sel)
    return np.ascontiguousarray(t.reshape(lead + (st.size(rows), st.size(cols))))


def _view_shape(st: Structure, vs: Vars, inside: Vars) -> tuple[int, ...]:
    """Shape that lines a factor over ``vs`` up with a product over ``inside``."""
    return tuple(st.cards[v] if v in vs else 1 for v in inside) + (-1,)


def _indicator(st: Structure, table: Vars, picks: Sequence[Vars]) -> np.ndarray:
    """0/1 rows summing a table over ``table`` to the joint of each tuple in ``picks``."""
    grid = np.indices(tuple(st.cards[v] for v in table)).reshape(len(table), st.size(table))
    blocks = []
    for vs in picks:
        k = st.size(vs)
        idx = np.zeros(grid.shape[1], dtype=np.intp)
        for v in vs:
            idx = idx * st.cards[v] + grid[table.index(v)]
        block = np.zeros((k, grid.shape[1]))
        block[idx, np.arange(grid.shape[1])] = 1.0
        blocks.append(block)
    return np.vstack(blocks) if blocks else np.zeros((0, grid.shape[1]))


class _Clique:
    """The compiled pieces of one dynamic clique."""

    def __init__(self) -> None:
        self.id = 0
        self.home = 0  # the clique of the junction tree
        self.q: Vars = ()
        self.s: Vars = ()
        self.u: Vars = ()
        self.lam_index: np.ndarray | None = None  # gather rows into the λ buffer
        self.lam_slice: tuple[int, int] | None = None  # or one λ's rows
        self.lam_slices: list[tuple[int, int]] = []  # each λ's rows (the batch path)
        self.lam_shape: tuple[int, ...] = ()
        self.children: list[tuple[int, tuple[int, ...]]] = []  # (position, view shape in Q)
        # the constant factors (potentials, with their variables) the tables are built
        # from, and the tables' axes: W over (S, Q); K over the Z-read nodes' states × U
        self.consts: list[tuple[np.ndarray, Vars]] = []
        self.w_axes: tuple[Vars, Vars] = ((), ())
        self.k_axes: tuple[Vars, Vars] | None = None
        self.fold = False  # the root's rows are [w; m ∘ w] @ D
        self.m: np.ndarray = np.zeros(0)  # 0/1 rows read from B
        self.rows: tuple[int, int] = (0, 0)
        self.k_rows: tuple[int, int] = (0, 0)
        self.s_shape: tuple[int, ...] = ()
        self.q_shape: tuple[int, ...] = ()
        # per dynamic child: (position, first row, end row, None) when its μ ∘ ν is read
        # by the matmul, or (position, 0, 0, axes of Q to sum out of B)
        self.sep_rows: list[tuple[int, int, int, tuple[int, ...] | None]] = []
        self.q_full: tuple[int, ...] = ()
        # the root when its λ and its children's messages cover disjoint variables:
        # f = Λ · W · Y with W over (λ variables, child variables); m2 reads Y ∘ ∂f/∂Y
        self.split = False
        self.m2: np.ndarray | None = None
        self.rows2: tuple[int, int] = (0, 0)


class Circuit:
    """The compiled circuit of one evidence pattern (built by :func:`compile_circuit`).

    Its constant tables depend on the states of the hard-evidence nodes; :meth:`bind`
    builds them for one tuple of states (and keeps the last :data:`BOUND` tuples)."""

    def __init__(self, st: Structure, hard: Vars, cliques: list[_Clique], n_rows: int,
                 node_rows: list[tuple[int, int, int]], lam_rows: list[tuple[int, int, int]]) -> None:
        self.structure = st
        self.hard = hard
        self.cliques = cliques
        self.n_rows = n_rows
        self.node_rows = node_rows  # (node id, first row, end row) in the output buffer
        self.lam_rows = lam_rows  # (node id, first row, end row) in the λ buffer
        self._up = list(reversed(cliques))
        # a circuit of one clique whose D is the Kronecker product A ⊗ B of its λ (A the
        # first half of them): one query reads every row of [rows of B; K] @ (A ⊗ B) as
        # ((that matrix as (rows × |A|, |B|)) @ B) @ A, never building D
        self.lone: tuple[np.ndarray, np.ndarray, int] | None = None
        self._lone_in_order = False
        c = cliques[0]
        if len(cliques) == 1 and c.fold and not c.children and c.lam_index is not None and not c.split:
            half = len(c.lam_slices) // 2
            self.lone = (_kron_rows(c.lam_slices[:half]), _kron_rows(c.lam_slices[half:]),
                         int(np.prod([b - a for a, b in c.lam_slices[:half]])))
        # the one-clique reading's rows are the output's, in its order
        a, b = c.rows
        self._lone_in_order = a == 0 and b + (c.k_rows[1] - c.k_rows[0] if c.k_axes is not None else 0) == n_rows \
            and (c.k_axes is None or c.k_rows[0] == b)
        self._bound: dict[tuple[int, ...], list[tuple[Any, ...]]] = {}
        self._seen: set[tuple[int, ...]] = set()
        self.info: dict[str, Any] = {}
        self.size = 0

    def ready(self, states: tuple[int, ...]) -> list[tuple[Any, ...]] | None:
        """The tables for ``states`` if built, or built now when ``states`` was asked
        for before; ``None`` the first time (building the tables costs about as much as
        ten junction-tree queries, so a tuple seen once is left to the junction tree)."""
        tables = self._bound.get(states)
        if tables is not None:
            return tables
        if states in self._seen:
            return self.bind(states)
        if len(self._seen) >= 4 * BOUND:
            self._seen.clear()
        self._seen.add(states)
        return None

    def bind(self, states: tuple[int, ...]) -> list[tuple[Any, ...]]:
        """Per clique ``(W, Wᵀ, rows matrix, K)`` for the hard-evidence states ``states``."""
        tables = self._bound.get(states)
        if tables is not None:
            return tables
        st = self.structure
        fixed = dict(zip(self.hard, states))
        tables = []
        size = 0
        for cl in self.cliques:
            factors = []
            for arr, vs in cl.consts:
                if fixed.keys() & set(vs):
                    arr = arr[tuple(fixed.get(v, slice(None)) for v in vs)]
                    vs = tuple(v for v in vs if v not in fixed)
                factors.append((arr, vs))
            w = _matrix(st, factors, *cl.w_axes)
            m = np.vstack([w, cl.m * w]) if cl.fold else cl.m
            k = None
            if cl.k_axes is not None:
                k = np.vstack([_matrix(st, factors, (v,), cl.k_axes[1]) for v in cl.k_axes[0]])
            entry: tuple[Any, ...] = (w, np.ascontiguousarray(w.T), m, k)
            if self.lone is not None:
                both = m if k is None else np.vstack([m, k])
                entry += (np.ascontiguousarray(both.reshape(-1, both.shape[1] // self.lone[2])),)
            for j, t in enumerate(entry):
                if t is not None:
                    t.setflags(write=False)
                    size += t.size if j < 4 else 0  # the one-clique reading's matrix repeats m and k
            tables.append(entry)
        if len(self._bound) >= BOUND:
            self._bound.pop(next(iter(self._bound)))
        self._bound[states] = tables
        if not self.info:
            self.size = size + sum(0 if cl.m2 is None else cl.m2.size for cl in self.cliques)
            ops = 0
            for cl in self.cliques:
                ops += (2 if cl.lam_index is not None else 0) + len(cl.children) + 2 * len(cl.sep_rows)
                ops += (7 if cl.split else 4) + (2 if cl.k_axes is not None else 0)
            self.info = {"cliques": len(self.cliques), "table_entries": self.size, "array_ops": ops}
        return tables

    def run(self, lam: np.ndarray, tables: list[tuple[Any, ...]]) -> tuple[np.ndarray, np.ndarray]:
        """Unnormalised marginals ``(n_rows, ...)`` and f = P(evidence) for the λ buffer
        ``lam`` (every evidence node's λ stacked, ``(L,)`` for one query or ``(L, n)``
        for n rows: the batch axis is last throughout) and the :meth:`bind` tables of
        the rows' hard-evidence states."""
        tail = lam.shape[1:]
        if self.lone is not None and not tail:
            return self._run_lone(lam, tables[0])
        flat = (-1,) + tail
        d: list[Any] = [None] * len(self.cliques)
        mu: list[Any] = [None] * len(self.cliques)
        for c in self._up:  # forward: children before parents
            i = c.id
            if c.lam_index is not None and not tail:  # one query: one gather
                x = lam[c.lam_index].prod(axis=0).reshape(c.lam_shape)
            elif c.lam_index is not None:  # a batch: the Kronecker product, factor by factor
                x = None
                for lo, hi in c.lam_slices:
                    y = lam[lo:hi]
                    x = y if x is None else (x[:, None] * y[None]).reshape((-1,) + tail)
                x = x.reshape(c.lam_shape + tail)
            elif c.lam_slice is not None:
                x = lam[c.lam_slice[0]:c.lam_slice[1]].reshape(c.lam_shape + tail)
            else:
                x = None
            if c.split:  # the root's D = Λ ⊗ Y: keep the two factors apart
                ys: np.ndarray | None = None
                for pos, shape in c.children:
                    t = mu[pos].reshape(shape + tail)
                    ys = t if ys is None else ys * t
                assert ys is not None  # a split root has children (_build_split)
                d[i] = (x.reshape(flat), ys.reshape(flat))
                continue
            for pos, shape in c.children:
                y = mu[pos].reshape(shape + tail)
                x = y if x is None else x * y
            dq = x.reshape(flat)
            d[i] = dq
            if i:
                mu[i] = tables[i][0] @ dq
        out = np.empty((self.n_rows,) + tail)
        nu: list[Any] = [None] * len(self.cliques)
        for c in self.cliques:  # backward: parents before children
            i = c.id
            w, wt, m, k = tables[i][:4]
            dq = d[i]
            a, b = c.rows
            if c.split:
                lq, yq = d[i]
                gl = w @ yq  # ∂f/∂Λ
                bl = lq * gl
                out[0] = bl.sum(axis=0)
                np.matmul(m, bl, out=out[a:b])
                bq = yq * (wt @ lq)  # Y ∘ ∂f/∂Y
                assert c.m2 is not None  # _build_split sets it
                np.matmul(c.m2, bq, out=out[c.rows2[0]:c.rows2[1]])
                if k is not None:
                    z = (lq[:, None] * yq[None]).reshape(flat)
                    np.matmul(k, z, out=out[c.k_rows[0]:c.k_rows[1]])
                for pos, lo, hi, axes in c.sep_rows:
                    sigma = out[lo:hi] if axes is None else bq.reshape(c.q_full + tail).sum(axis=axes).reshape(flat)
                    nu[pos] = sigma / np.maximum(mu[pos], _FLOOR)
                continue
            if i == 0:
                bq = None
                np.matmul(m, dq, out=out[a:b])
                z = dq
            else:
                bq = (wt @ nu[i]) * dq
                np.matmul(m, bq, out=out[a:b])
                z = None
            if k is not None:
                if z is None:
                    z = (nu[i].reshape(c.s_shape + tail) * dq.reshape(c.q_shape + tail)).reshape(flat)
                np.matmul(k, z, out=out[c.k_rows[0]:c.k_rows[1]])
            for pos, lo, hi, axes in c.sep_rows:
                if axes is None:
                    sigma = out[lo:hi]
                else:  # a large separator: summed out of B directly
                    if bq is None:
                        bq = dq * w.reshape(flat[:1] + (1,) * len(tail))
                    sigma = bq.reshape(c.q_full + tail).sum(axis=axes).reshape(flat)
                nu[pos] = sigma / np.maximum(mu[pos], _FLOOR)
        return out, out[0]


    def _run_lone(self, lam: np.ndarray, entry: tuple[Any, ...]) -> tuple[np.ndarray, np.ndarray]:
        c = self.cliques[0]
        ia, ib, na = self.lone  # type: ignore[misc]
        y = (entry[4] @ lam[ib].prod(axis=0)).reshape(-1, na) @ lam[ia].prod(axis=0)
        if self._lone_in_order:
            return y, y[0]
        a, b = c.rows
        out = np.empty(self.n_rows)
        out[a:b] = y[:b - a]
        if c.k_axes is not None:
            out[c.k_rows[0]:c.k_rows[1]] = y[b - a:]
        return out, out[0]


def _kron_rows(slices: Sequence[tuple[int, int]]) -> np.ndarray:
    """Rows to gather from the λ buffer whose product down the first axis is the
    Kronecker product of the λ at ``slices`` (the last varying fastest)."""
    grid = np.indices([b - a for a, b in slices]).reshape(len(slices), -1)
    return np.ascontiguousarray(np.stack([a + grid[j] for j, (a, _) in enumerate(slices)]))


def compile_circuit(trees: Sequence[Structure], evidence_vars: Sequence[int], limit: int,
                    hard: Sequence[int] = (), batch: int = 1, reads: Collection[int] | None = None,
                    lam_at: Mapping[int, int] | None = None) -> Circuit:
    """The circuit for evidence on ``evidence_vars`` (their λ stacked in that order), on
    whichever of the junction trees ``trees`` (and root) makes it cheapest for
    evaluations of ``batch`` rows at a time: an array operation counts as
    :data:`OP_ENTRIES` table entries of one row (its call overhead is paid once per
    evaluation, its arithmetic once per row, so a batch circuit has more, smaller
    operations than a single query's). The posteriors of the ``hard`` nodes are not
    computed (they are their one-hot λ); a node of ``evidence_vars`` not in ``hard``
    enters through its λ, one-hot or not. With ``reads`` only those nodes' posteriors
    are (P(evidence) always is): the circuit has no rows for the others. ``lam_at``
    gives each evidence node's first row in a λ buffer of the caller's (a larger one, of
    which the circuit reads those rows only); by default they are stacked in order.

    Raises :class:`TooLarge` when its constant tables would hold more than ``limit``
    entries in all (or a compile-time contraction is too wide for numpy).
    """
    ev = tuple(evidence_vars)
    hard_set = set(hard)
    best = None
    for st in trees:
        # hard evidence conditions the network: the observed nodes leave every clique
        # (each constant table is built for the observed states, see Circuit.bind); soft
        # evidence enters as λ
        cst = dataclasses.replace(st, cliques=[tuple(v for v in c if v not in hard_set) for c in st.cliques])
        n_cl = len(st.cliques)
        homed: dict[int, list[int]] = {}
        for v in ev:
            if v not in hard_set:
                homed.setdefault(st.home[v], []).append(v)
        if not homed:
            raise TooLarge("no soft evidence")
        candidates = sorted(range(n_cl), key=lambda c: (c not in homed, st.size(st.cliques[c]), c))[:_ROOTS]
        for root in candidates:
            lay = _layout(cst, homed, root, hard_set, reads)
            if lay["cost"] > limit:
                continue
            score = OP_ENTRIES * lay["ops"] + batch * lay["cost"]
            if best is None or score < best[0]:
                best = (score, st, homed, lay)
    if best is None:
        raise TooLarge(f"every circuit holds more than {limit} table entries")
    _, st, homed, lay = best
    circ = _build(st, ev, tuple(hard), homed, lay, lam_at)
    circ.bind(tuple(0 for _ in hard))  # builds one set of tables: checks the contractions
    return circ


def _layout(st: Structure, homed: dict[int, list[int]], root: int, hard: set[int],
            reads: Collection[int] | None = None) -> dict[str, Any]:
    """Rooted tree, dynamic cliques and where each node is read, with the cost."""
    parent = {root: -1}
    order = [root]
    for c in order:
        for k in st.adjacency[c]:
            if k not in parent:
                parent[k] = c
                order.append(k)
    dynamic: dict[int, bool] = {}
    for c in reversed(order):
        dynamic[c] = c in homed or any(dynamic[k] for k in st.adjacency[c] if parent.get(k) == c)
    dyn = [c for c in order if dynamic[c]]
    host: dict[int, int] = {}  # constant clique -> the dynamic clique it hangs from
    for c in order:
        if not dynamic[c]:
            p = parent[c]
            host[c] = p if dynamic[p] else host[p]
    sep = {c: (tuple(sorted(set(st.cliques[c]) & set(st.cliques[parent[c]]))) if parent[c] >= 0 else ())
           for c in order}
    q: dict[int, Vars] = {}
    for c in dyn:
        vs = set(homed.get(c, ()))
        for k in st.adjacency[c]:
            if parent.get(k) == c and dynamic[k]:
                vs |= set(sep[k])
        q[c] = tuple(sorted(vs))
    # where each node is read: from B of the smallest Q holding it, else from Z of the
    # dynamic clique holding it (or hosting the constant subtree that does)
    read_b: dict[int, int] = {}
    read_z: dict[int, int] = {}
    for v in range(len(st.cards)):
        if v in hard or (reads is not None and v not in reads):
            continue
        inq = [c for c in dyn if v in q[c]]
        if inq:
            read_b[v] = min(inq, key=lambda c: (st.size(q[c]), c))
            continue
        holders = [c for c in dyn if v in st.cliques[c]]
        if not holders:
            holders = [host[c] for c in order if not dynamic[c] and v in st.cliques[c]]
        read_z[v] = min(holders, key=lambda c: (st.size(tuple(sorted(set(sep[c]) | set(q[c])))), c))
    cost = 0
    ops = 0
    for c in dyn:
        kids = [k for k in st.adjacency[c] if parent.get(k) == c and dynamic[k]]
        n_lam = len(homed.get(c, ()))
        ops += 4 + len(kids) * 3 + (2 if n_lam > 1 else 0)
        if n_lam > 1:  # the λ product: a gather, dearer per element than a matrix entry
            cost += _GATHER * n_lam * st.size(tuple(homed[c]))
        ops += 2 if any(h == c for h in read_z.values()) else 0
        u = tuple(sorted(set(sep[c]) | set(q[c])))
        rows_b = sum(st.cards[v] for v, h in read_b.items() if h == c)
        seps = [st.size(sep[k]) for k in st.adjacency[c] if parent.get(k) == c and dynamic[k]]
        rows_b += sum(k for k in seps if k <= _SEP_ROWS)
        rows_z = sum(st.cards[v] for v, h in read_z.items() if h == c)
        cost += (2 * st.size(sep[c]) + rows_b + 1 + sum(1 for k in seps if k > _SEP_ROWS)) * st.size(q[c])
        cost += rows_z * st.size(u)
    return {"root": root, "parent": parent, "order": order, "dynamic": dynamic, "dyn": dyn, "host": host,
            "sep": sep, "q": q, "read_b": read_b, "read_z": read_z, "cost": cost, "ops": ops}


def _build(st: Structure, ev: Vars, hard: Vars, homed: dict[int, list[int]], lay: dict[str, Any],
           given: Mapping[int, int] | None = None) -> Circuit:
    parent, order, dynamic, dyn, host = lay["parent"], lay["order"], lay["dynamic"], lay["dyn"], lay["host"]
    sep, q, read_b, read_z = lay["sep"], lay["q"], lay["read_b"], lay["read_z"]
    lam_at: dict[int, int] = {}
    row = 0
    for v in ev:
        lam_at[v] = row if given is None else given[v]
        row += st.cards[v]
    pos = {c: i for i, c in enumerate(dyn)}
    # the constant factors of each dynamic clique: its potential and every clique of the
    # constant subtrees hanging from it
    consts: dict[int, list[tuple[np.ndarray, Vars]]] = {c: [(st.potentials[c], st.cliques[c])] for c in dyn}
    for c in order:
        if not dynamic[c]:
            consts[host[c]].append((st.potentials[c], st.cliques[c]))
    out_rows = 1  # row 0: f
    node_rows: list[tuple[int, int, int]] = []
    cliques: list[_Clique] = []
    for c in dyn:
        cl = _Clique()
        cl.id = pos[c]
        cl.home = c
        qv, sv = q[c], sep[c]
        uv = tuple(sorted(set(qv) | set(sv)))
        cl.q, cl.s, cl.u = qv, sv, uv
        lams = sorted(homed.get(c, ()))
        if len(lams) == 1:
            cl.lam_slice = (lam_at[lams[0]], lam_at[lams[0]] + st.cards[lams[0]])
        elif lams:
            grid = np.indices(tuple(st.cards[v] for v in lams)).reshape(len(lams), st.size(lams))
            cl.lam_index = np.ascontiguousarray(
                np.stack([lam_at[v] + grid[j] for j, v in enumerate(lams)]))
            cl.lam_slices = [(lam_at[v], lam_at[v] + st.cards[v]) for v in lams]
        cl.lam_shape = _view_shape(st, tuple(lams), qv)
        kids = [k for k in st.adjacency[c] if parent.get(k) == c and dynamic[k]]
        cl.children = [(pos[k], _view_shape(st, sep[k], qv)) for k in kids]
        cvars = tuple(sorted(set().union(*[set(sep[k]) for k in kids]))) if kids else ()
        if c == lay["root"] and lams and kids and not set(lams) & set(cvars):
            out_rows = _build_split(st, cl, consts[c], tuple(lams), cvars, kids, sep, pos, read_b, read_z,
                                    node_rows)
            cliques.append(cl)
            continue
        cl.consts = consts[c]
        cl.w_axes = (sv, qv)
        # rows read from B: nodes, then each dynamic child's μ ∘ ν
        b_nodes = [v for v in sorted(read_b) if read_b[v] == c]
        small = [k for k in kids if st.size(sep[k]) <= _SEP_ROWS]
        picks: list[Vars] = [(v,) for v in b_nodes] + [sep[k] for k in small]
        m = _indicator(st, qv, picks)
        start = out_rows
        n_m = m.shape[0]
        if c == lay["root"]:
            cl.fold = True  # at the root B = w ∘ D: the rows are [w; m ∘ w] @ D, row 0 is f
            n_m += 1
            start = 0
        cl.m = np.ascontiguousarray(m)
        cl.rows = (start, start + n_m)
        r = _node_rows(st, b_nodes, start + (1 if c == lay["root"] else 0), node_rows)
        _sep_rows(st, cl, qv, kids, small, sep, pos, r)
        out_rows = max(out_rows, start + n_m)
        z_nodes = [v for v in sorted(read_z) if read_z[v] == c]
        if z_nodes:
            out_rows = _downward_rows(st, cl, z_nodes, uv, out_rows, node_rows)
            cl.s_shape = _view_shape(st, sv, uv)
            cl.q_shape = _view_shape(st, qv, uv)
        cliques.append(cl)
    for cl in cliques:
        for arr in (cl.m, cl.m2):
            if arr is not None:
                arr.setflags(write=False)
    lam_rows = [(v, lam_at[v], lam_at[v] + st.cards[v]) for v in ev]
    return Circuit(st, hard, cliques, out_rows, node_rows, lam_rows)


def _build_split(st: Structure, cl: _Clique, consts: list[tuple[np.ndarray, Vars]], lams: Vars, cvars: Vars,
                 kids: list[int], sep: dict[int, Vars], pos: dict[int, int], read_b: dict[int, int],
                 read_z: dict[int, int], node_rows: list[tuple[int, int, int]]) -> int:
    """Fill the root ``cl`` whose Λ (over ``lams``) and children (over ``cvars``) do not
    share a variable; return the number of output rows used."""
    cl.split = True
    cl.q, cl.u = lams + cvars, lams + cvars
    cl.consts = consts
    cl.w_axes = (lams, cvars)
    cl.lam_shape = (-1,)
    cl.children = [(pos[k], _view_shape(st, sep[k], cvars)) for k in kids]
    mine = {v for v, h in read_b.items() if h == cl.home}
    l_nodes = [v for v in lams if v in mine]
    c_nodes = [v for v in cvars if v in mine]
    small = [k for k in kids if st.size(sep[k]) <= _SEP_ROWS]
    r = 1  # row 0: f
    cl.m = np.ascontiguousarray(_indicator(st, lams, [(v,) for v in l_nodes]))
    cl.rows = (r, r + cl.m.shape[0])
    r = _node_rows(st, l_nodes, r, node_rows)
    cl.m2 = np.ascontiguousarray(_indicator(st, cvars, [(v,) for v in c_nodes] + [sep[k] for k in small]))
    cl.rows2 = (r, r + cl.m2.shape[0])
    r = _sep_rows(st, cl, cvars, kids, small, sep, pos, _node_rows(st, c_nodes, r, node_rows))
    z_nodes = [v for v in sorted(read_z) if read_z[v] == cl.home]
    if z_nodes:
        r = _downward_rows(st, cl, z_nodes, lams + cvars, r, node_rows)
    return r


def _node_rows(st: Structure, nodes: Sequence[int], r: int, node_rows: list[tuple[int, int, int]]) -> int:
    """Give each of ``nodes`` its marginal's output rows from row ``r`` on; the next free row."""
    for v in nodes:
        node_rows.append((v, r, r + st.cards[v]))
        r += st.cards[v]
    return r


def _sep_rows(st: Structure, cl: _Clique, qv: Vars, kids: Sequence[int], small: Sequence[int],
              sep: dict[int, Vars], pos: dict[int, int], r: int) -> int:
    """The children's separator messages out of ``cl`` (its table over ``qv``): a small
    separator gets output rows from row ``r`` on, a large one is summed out of the table
    (the axes to sum). Returns the next free row."""
    for k in small:
        cl.sep_rows.append((pos[k], r, r + st.size(sep[k]), None))
        r += st.size(sep[k])
    cl.q_full = tuple(st.cards[v] for v in qv)
    for k in kids:
        if k not in small:
            cl.sep_rows.append((pos[k], 0, 0, tuple(j for j, v in enumerate(qv) if v not in sep[k])))
    return r


def _downward_rows(st: Structure, cl: _Clique, z_nodes: Sequence[int], inside: Vars, r: int,
                   node_rows: list[tuple[int, int, int]]) -> int:
    """The nodes whose marginals ``cl`` reads downward (over ``inside``), from row ``r``
    on; the next free row."""
    cl.k_axes = (tuple(z_nodes), inside)
    cl.k_rows = (r, r + sum(st.cards[v] for v in z_nodes))
    return _node_rows(st, z_nodes, r, node_rows)
