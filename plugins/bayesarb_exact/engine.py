"""The exact inference engine, on numpy, with two paths per evidence pattern:

* the compiled path, for a pattern with soft evidence whose plan stays within
  ``circuit_limit`` table entries: the network polynomial split into independent
  factors (:mod:`bayesarb_exact._factored`: independent evidence roots in closed form,
  one core circuit, barren nodes read downward from their parents' posteriors) or,
  where it does not split, one circuit (:mod:`bayesarb_exact._circuit`) evaluated
  forward for P(evidence) and backward for every marginal;
* junction-tree message passing compiled per pattern (:mod:`bayesarb_exact._junction`):
  every other pattern and query, and the rescaled, underflow-safe answers.

``metadata["path"]`` says which answered the last query.

Evidence enters as likelihood vectors λ: hard evidence is the one-hot vector of the
observed state, soft evidence the given vector scaled to a maximum of 1 (a positive
factor never changes a posterior, and it keeps every intermediate value at most 1).
Each node's posterior is its row of the stacked unnormalised marginals divided by the
row's own sum, so a hard-evidence node comes out exactly one-hot.

Probability zero is told apart from floating-point underflow: when a row's P(evidence)
comes out below :data:`TINY`, that row is recomputed with every message rescaled to a
maximum of 1, and only a message or marginal that is exactly zero there means the
evidence is impossible.
"""

from __future__ import annotations

from collections.abc import Collection, Mapping, Sequence
from itertools import chain
from typing import Any, Literal, NoReturn

import numpy as np

from bayesarb.bayesnet import BayesianNetwork, Evidence, EvidenceBatch
from bayesarb.errors import EvidenceError, ImpossibleEvidenceError, InputError, UnknownNameError
from bayesarb.interfaces import InferenceEngine
from bayesarb.temporal import TemporalFilter

from ._circuit import Circuit, TooLarge, compile_circuit
from ._factored import Factored, NotFactored, compile_factored
from ._junction import Program, Structure, build_structure, compile_program

__all__ = ["ExactEngine", "Plan", "TINY", "COMPILED", "JUNCTION_TREE"]

#: The two paths a query can take (``metadata["path"]``).
COMPILED, JUNCTION_TREE = "compiled circuit", "junction tree"

#: Batches run in chunks of this many rows (the compiled plan's in chunks of CIRCUIT_CHUNK,
#: which its layout is chosen for).
CHUNK = 1024
CIRCUIT_CHUNK = 512

#: Default ``circuit_limit``: the most constant-table entries a compiled circuit may hold.
CIRCUIT_LIMIT = 2**18

#: A batch plan whose tables are bound per tuple of hard states answers a batch with at
#: most one tuple per this many rows (plus one); each tuple costs a set of tables and a pass.
GROUP_ROWS = 16

#: A plan keeps the narrowed plans (``marginals``) of at most this many tuples of nodes.
SUBSETS_KEPT = 64

#: Below this P(evidence) a row is recomputed in the rescaled (underflow-safe) mode.
TINY = 1e-250
_INF = float("inf")

_PRODUCT, _MATMUL, _EINSUM, _MUL = 0, 1, 2, 3
_KINDS = {"product": _PRODUCT, "matmul": _MATMUL, "einsum": _EINSUM, "mul": _MUL}


def _execute(program: Program, compiled: list[tuple[Any, ...]], lams: list[np.ndarray],
             n: int, scaled: bool) -> tuple[list[Any], np.ndarray | None]:
    """Run the dynamic steps; return the slot values and (scaled mode) the rows whose
    evidence is impossible."""
    vals: list[Any] = lams + [None] * (program.n_slots - len(lams))
    zero = None
    d: Any  # the product of the step's dynamic factors; None when it has none
    for code, refs, shapes, const, subs, d_size, outs, plain in compiled:
        if not refs:
            d = None
        elif plain:
            d = vals[refs[0]]
        else:
            d = vals[refs[0]].reshape(shapes[0])
            for r, sh in zip(refs[1:], shapes[1:]):
                d = d * vals[r].reshape(sh)
        if code == _MATMUL:
            res = const @ d.reshape(d_size, n)
        elif code == _EINSUM:
            res = np.einsum(subs, const, d, order="C")
        elif code == _MUL:
            res = const if d is None else (d if const is None else d * const)
        else:
            res = d
        single = len(outs) == 1
        for slot, lo, hi, shape, message, post_refs, post_shapes, after in outs:
            part = (res if single else res[lo:hi]).reshape(shape)
            for r, sh in zip(post_refs, post_shapes):
                part = part * vals[r].reshape(sh)
            if after is not None:
                part = after @ part.reshape(-1, n)
            if scaled and message:
                peak = part.reshape(-1, n).max(axis=0)
                hit = peak <= 0
                zero = hit if zero is None else (zero | hit)
                part = part / np.where(hit, 1.0, peak)
            vals[slot] = part
    return vals, zero


#: Merge limits of the junction trees a pattern's circuit is compiled on (besides the
#: engine's own ``merge_limit``): larger cliques mean fewer array operations.
CIRCUIT_MERGES = (4096, 16384, 65536)

class Plan:
    """Everything fixed for one evidence pattern: which nodes have hard and which soft
    evidence. Built once per engine and pattern, then reused by every query."""

    def __init__(self, engine: "ExactEngine", hard: Sequence[str], soft: Sequence[str]) -> None:
        model = engine.model
        st = engine.structure
        self.model = model
        self.structure = st
        self.hard_names = tuple(hard)
        self.soft_names = tuple(soft)
        idx = model.index
        self.hard_vars = tuple(idx[n] for n in self.hard_names)
        self.soft_vars = tuple(idx[n] for n in self.soft_names)
        self.program = compile_program(st, self.hard_vars + self.soft_vars)
        #: the compiled circuit of this pattern, or ``None`` (then the junction tree
        #: answers every query); ``why_not`` says why there is none
        self._engine = engine
        self.circuit: Circuit | Factored | None
        self.circuit, self.why_not = self._compile_single()
        #: which path answered the last query
        self.last_path = COMPILED if self.circuit is not None else JUNCTION_TREE
        self.compiled = []
        for s in self.program.steps:
            plain = len(s.refs) == 1 and s.shapes[0][:-1] == tuple(k for k in s.shapes[0][:-1] if k != 1) \
                and s.kind != "product"
            self.compiled.append((_KINDS[s.kind], s.refs, s.shapes, s.const, s.subs, s.d_size,
                                  s.outs, plain))
        # output rows of each marginal place, and each node's rows
        self.place_rows = []
        row = 0
        for (kind, where, vs) in st.places:
            k = sum(st.cards[v] for v in vs)
            self.place_rows.append((row, row + k))
            row += k
        self.n_rows = row
        self.node_rows = [(n.name, st.offsets[i], st.offsets[i] + n.cardinality) for i, n in enumerate(model.nodes)]
        starts = sorted(st.offsets)
        self._starts = np.array(starts, dtype=np.intp)
        self._repeat = np.diff(np.append(self._starts, row))
        self._state_maps = []
        for name in self.hard_names:
            node = model.node(name)
            smap: dict[Any, int] = {s: i for i, s in enumerate(node.states)}
            smap.update({i: i for i in range(node.cardinality)})
            self._state_maps.append(smap)
        self._hard_cards = tuple(model.node(n).cardinality for n in self.hard_names)
        self._hard_cards_col = np.array(self._hard_cards, dtype=np.uint64)[:, None]
        # a batch's one-hot rows: row r is 1 where hard node _hard_owner[r] is in state
        # _hard_state_col[r]
        self._hard_end = sum(self._hard_cards)
        self._hard_owner = np.repeat(np.arange(len(self._hard_cards)), self._hard_cards)
        self._hard_state_col = np.concatenate([np.arange(k) for k in self._hard_cards] or [np.arange(0)]).astype(np.intp)[:, None]
        ks = [model.node(n).cardinality for n in self.soft_names]
        self._soft_cards = tuple(ks)
        self._uniform = bool(ks) and len(set(ks)) == 1
        self._soft_shape = (len(ks), ks[0]) if ks else (0, 0)
        # soft-evidence nodes grouped by cardinality: one array check per group per query
        groups: dict[int, list[int]] = {}
        for i, k in enumerate(ks):
            groups.setdefault(k, []).append(i)
        # where each node's λ sits in a query's λ vector: hard nodes, then soft ones
        self._lam_bounds = []
        at = 0
        for name in self.hard_names + self.soft_names:
            k = model.node(name).cardinality
            self._lam_bounds.append((at, at + k))
            at += k
        self._lam_size = at
        self._hard_at = tuple(a for a, _ in self._lam_bounds[:len(self.hard_names)])
        soft_at = self._lam_bounds[len(self.hard_names):]
        # one query's likelihoods, flattened: each node's length, first entry and owner
        self._soft_lens = list(ks)
        self._soft_at = soft_at[0][0] if soft_at else at
        self._soft_size = at - self._soft_at
        self._soft_starts = np.array([a - self._soft_at for a, _ in soft_at], dtype=np.intp)
        self._soft_owner = np.repeat(np.arange(len(ks)), ks).astype(np.intp)
        self._soft_groups = tuple(
            (len(pos), k, tuple(pos),
             slice(soft_at[0][0], at) if self._uniform
             else np.array([j for i in pos for j in range(*soft_at[i])], dtype=np.intp))
            for k, pos in groups.items())
        self._circuit_rows = self._rows_of(self.circuit) if self.circuit is not None else []
        # per tuple of node names asked for: the plan that reads only those (see _reads)
        self._subsets: dict[tuple[str, ...], tuple[Circuit | Factored | None, list[tuple[str, bool, int, int]],
                                                   list[tuple[str, int, int]]]] = {}
        # the batch plan, built at the first batch (False: there is none)
        self._batch: Circuit | Factored | Literal[False] | None = None
        self._batch_rows: list[tuple[str, bool, int, int]] = []

    @property
    def info(self) -> dict[str, Any]:
        """What the plan does, for benchmarks and curious users."""
        return {
            "hard": list(self.hard_names),
            "soft": list(self.soft_names),
            "flops_per_row": self.program.flops_per_row,
            **self.program.info,
            "compiled": self.circuit is not None,
            "circuit": dict(self.circuit.info) if self.circuit is not None else {"refused": self.why_not},
        }

    def _compile_single(self, reads: Sequence[int] | None = None) -> tuple[Circuit | Factored | None, str]:
        """The compiled plan of single queries (of the nodes ``reads`` only, if given),
        or ``None`` and why there is none (then the junction tree answers)."""
        engine = self._engine
        if not engine.compiled:
            return None, "disabled (compiled=False)"
        try:  # independent parts in closed form, the rest in one core circuit
            return compile_factored(self.model, engine.circuit_structures, self.hard_vars, self.soft_vars,
                                    engine.circuit_limit, reads=reads), ""
        except (NotFactored, TooLarge):
            try:
                return compile_circuit(engine.circuit_structures(), self.hard_vars + self.soft_vars,
                                       engine.circuit_limit, self.hard_vars, reads=reads), ""
            except TooLarge as exc:
                return None, str(exc)

    def _evaluate(self, circuit: Circuit, lam: np.ndarray, tables: list[Any]) -> np.ndarray | None:
        """The compiled circuit's posteriors stacked ``(rows, ...)`` for the λ vector
        ``lam`` (``(L,)``, or ``(L, n)`` for n rows) and the tables of their hard states;
        ``None`` when some row's P(evidence) is below :data:`TINY` (zero or
        underflowing: the junction tree, with its rescaled mode, answers those)."""
        u, f = circuit.run(lam, tables)
        if not f.min() > TINY:
            return None
        u /= f
        return u

    # -- single query --------------------------------------------------------------
    def single(self, hard: Mapping[str, Any], soft: Mapping[str, Any],
               nodes: tuple[str, ...] | None = None) -> dict[str, np.ndarray]:
        """Every node's posterior, or only those of ``nodes`` (from a plan that computes
        no more than they need, :meth:`_reads`)."""
        lam, states = self._single_buffer(hard, soft)
        if nodes is None:
            circuit, rows, tree_rows = self.circuit, self._circuit_rows, self.node_rows
        else:
            circuit, rows, tree_rows = self._reads(nodes)
        if circuit.__class__ is Factored:
            q, f = circuit.evaluate(lam, states)
            if f > TINY:
                self.last_path = COMPILED
                return {name: (q if mine else lam)[a:b] for name, mine, a, b in rows}
            tables = None
        else:
            tables = circuit.ready(states) if circuit is not None else None  # type: ignore[union-attr]
        if tables is not None:
            u = self._evaluate(circuit, lam, tables)  # type: ignore[arg-type]
            if u is not None:
                self.last_path = COMPILED
                return {name: (u if mine else lam)[a:b] for name, mine, a, b in rows}
        self.last_path = JUNCTION_TREE
        lams = [lam[a:b, None] for a, b in self._lam_bounds]
        p = self._run(lams, 1)
        if p is None:
            raise self._impossible_single(hard, soft)
        return {name: p[a:b, 0] for name, a, b in tree_rows}

    def _reads(self, nodes: tuple[str, ...]) -> tuple[Circuit | Factored | None, list[tuple[str, bool, int, int]],
                                                      list[tuple[str, int, int]]]:
        """For the posteriors of ``nodes`` only: the compiled plan that computes them and
        what they need, their rows in its output, and their rows in the junction tree's
        (built at the first query of that tuple of names, then kept)."""
        got = self._subsets.get(nodes)
        if got is None:
            known = self.model.index
            for name in nodes:
                if name not in known:
                    raise UnknownNameError("node", str(name), known, file=self.model.source)
            wanted = {known[name] for name in nodes}
            circuit = self._compile_single(sorted(wanted))[0] if self.circuit is not None else None
            rows = self._rows_of(circuit, wanted) if circuit is not None else []
            got = (circuit, rows, [r for r in self.node_rows if known[r[0]] in wanted])
            if len(self._subsets) >= SUBSETS_KEPT:
                self._subsets.clear()
            self._subsets[nodes] = got
        return got

    def _single_buffer(self, hard: Mapping[str, Any], soft: Mapping[str, Any]) -> tuple[np.ndarray, tuple[int, ...]]:
        """The λ of one query, checked, stacked in one vector (hard nodes' one-hot
        vectors, then soft nodes' likelihoods scaled to a maximum of 1), and the hard
        nodes' state indices."""
        lam = np.zeros(self._lam_size)
        states: list[int] = []
        for name, smap, at in zip(self.hard_names, self._state_maps, self._hard_at):
            state = hard[name]
            try:
                if state.__class__ is bool:
                    raise KeyError(state)
                i = smap[state]
            except (KeyError, TypeError):
                i = self.model.state_index(name, state)
            lam[at + i] = 1.0
            states.append(i)
        if self.soft_names:
            vecs = [soft[n] for n in self.soft_names]
            try:  # every likelihood in one array, checked and scaled at once
                for v, k in zip(vecs, self._soft_lens):  # ordered vectors of the node's length only
                    c = v.__class__
                    if (c is not list and c is not tuple and not (c is np.ndarray and v.ndim == 1)) or len(v) != k:
                        raise ValueError
                flat = np.fromiter(chain.from_iterable(vecs), float, self._soft_size)
            except (TypeError, ValueError):
                self._soft_error(vecs)
            peak = np.maximum.reduceat(flat, self._soft_starts)  # a NaN anywhere makes its peak NaN
            # a dozen peaks: checked as floats (a comparison with NaN is false)
            if not all(0.0 < x < _INF for x in peak.tolist()):
                self._soft_error(vecs)
            # no NaN is left (its peak would be NaN): the smallest value as a float
            if not min(flat.tolist()) >= 0.0:
                self._soft_error(vecs)
            np.divide(flat, peak[self._soft_owner], out=lam[self._soft_at:])
        return lam, tuple(states)

    def _soft_error(self, vecs: Sequence[Any]) -> None:
        for name, vec in zip(self.soft_names, vecs):
            self.model.check_likelihood(name, vec)  # raises, naming the node and what is wrong
        raise EvidenceError("invalid soft evidence")  # pragma: no cover - check_likelihood raised

    def _run(self, lams: list[np.ndarray], n: int, first_row: int = 0, total: int = 0) -> np.ndarray | None:
        """Posteriors stacked ``(rows, n)``. A single query (``total == 0``) returns
        ``None`` when the evidence is impossible; a batch raises, naming the rows."""
        u = self._unnormalised(lams, n, scaled=False)[0]
        sums = np.add.reduceat(u, self._starts, axis=0)
        low = sums.min(axis=0)
        if not total:
            if not low[0] > TINY:
                u, zero = self._unnormalised(lams, 1, scaled=True)
                sums = np.add.reduceat(u, self._starts, axis=0)
                if (zero is not None and zero[0]) or not sums.min() > 0:
                    return None
            return u / np.repeat(sums, self._repeat, axis=0)
        bad = np.flatnonzero(~(low > TINY))
        if bad.size:
            sub = [lam[:, bad] if lam.shape[-1] == n else lam for lam in lams]
            us, zero = self._unnormalised([np.ascontiguousarray(s) for s in sub], bad.size, scaled=True)
            ss = np.add.reduceat(us, self._starts, axis=0)
            dead = ~(ss.min(axis=0) > 0)
            if zero is not None:
                dead |= zero
            if dead.any():
                rows = bad[dead] + first_row
                exc = ImpossibleEvidenceError(self._impossible_rows(rows, total))
                exc.rows = rows.tolist()  # type: ignore[attr-defined]  # for callers that recover
                raise exc
            u[:, bad] = us
            sums[:, bad] = ss
        return u / np.repeat(sums, self._repeat, axis=0)

    def _unnormalised(self, lams: list[np.ndarray], n: int, scaled: bool) -> tuple[np.ndarray, np.ndarray | None]:
        vals, zero = _execute(self.program, self.compiled, lams, n, scaled)
        u = np.empty((self.n_rows, n))
        for (a, b), out in zip(self.place_rows, self.program.outputs):
            if out[0] == "const":
                u[a:b] = out[1][:, None]
            else:
                t = vals[out[1]].reshape(-1, n)
                u[a:b] = t if out[2] is None else out[2] @ t
        return u, zero

    def _describe(self, hard: Mapping[str, Any], soft: Mapping[str, Any]) -> str:
        """The evidence as given: a temporal network's virtual nodes (the previous tick's
        joint the filter passes on) are not the user's evidence, and are left out."""
        t = self.model.temporal
        virtual = t.virtual_names if t is not None else frozenset()
        parts = [f"{k}={v}" for k, v in hard.items() if k not in virtual]
        parts += [f"{k}~{np.round(np.asarray(v, dtype=float), 6).tolist()}" for k, v in soft.items()
                  if k not in virtual]
        return ", ".join(parts) or "none"

    def _impossible_single(self, hard: Mapping[str, Any], soft: Mapping[str, Any]) -> ImpossibleEvidenceError:
        return ImpossibleEvidenceError(
            f"the evidence {self._describe(hard, soft)} has probability zero under network "
            f"'{self.model.name}': no posterior exists",
            file=self.model.source,
        )

    def _impossible_rows(self, rows: np.ndarray, n: int) -> str:
        shown = ", ".join(str(int(r)) for r in rows[:20]) + (", ..." if rows.size > 20 else "")
        return (f"the evidence has probability zero under network '{self.model.name}' in "
                f"{rows.size} of {n} row(s): {shown}; no posterior exists for them")

    def batch_circuit(self) -> Circuit | Factored | None:
        """The pattern's compiled plan for batches (built at its first batch), or ``None``
        (then the junction tree answers them). Its layout is chosen for
        :data:`CIRCUIT_CHUNK` rows at a time (more, smaller array operations than the
        single-query plan's), and rows with different hard states share one pass: the
        factored plan selects each row's CPT slices of hard roots, and where it does not
        apply, every evidence node enters through its λ, hard evidence as one-hot
        columns."""
        if self._batch is None:
            self._batch = self._compile_batch()
            if self._batch is not False:
                self._batch_rows = self._rows_of(self._batch)
        return self._batch or None

    def _compile_batch(self) -> Circuit | Factored | Literal[False]:
        engine = self._engine
        if not engine.compiled:
            return False
        trees, limit = engine.circuit_structures, engine.circuit_limit
        ev = self.hard_vars + self.soft_vars
        for hard, soft in ((self.hard_vars, self.soft_vars), ((), ev)):
            try:
                return compile_factored(self.model, trees, hard, soft, limit, batch=CIRCUIT_CHUNK)
            except (NotFactored, TooLarge):
                pass
            if not hard:
                break
        for hard in ((), self.hard_vars) if self.hard_vars else ((),):
            try:  # hard evidence as one-hot λ, or (smaller tables) bound per tuple of states
                return compile_circuit(trees(), ev, limit, hard, batch=CIRCUIT_CHUNK)
            except TooLarge:
                pass
        return False

    def _rows_of(self, circ: Circuit | Factored, nodes: Collection[int] | None = None) -> list[tuple[str, bool, int, int]]:
        """Every node's rows in the plan's output (or those of ``nodes``), but a
        hard-evidence node's: its one-hot λ is its posterior (``(name, from the output,
        first row, end row)``)."""
        rows = {v: (True, a, b) for v, a, b in circ.node_rows}
        rows.update({v: (False, a, b) for v, a, b in circ.lam_rows if v in self.hard_vars})
        return [(n.name, *rows[i]) for i, n in enumerate(self.model.nodes) if nodes is None or i in nodes]

    def _evaluate_batch(self, lam: np.ndarray, states: np.ndarray, n: int) -> np.ndarray | None:
        """The batch plan's posteriors ``(rows, n)`` for the λ columns ``lam`` and hard
        states ``states`` ``(hard nodes, n)``, in chunks
        of at most :data:`CIRCUIT_CHUNK` rows; ``None`` when some row's P(evidence) is
        below :data:`TINY` (the junction tree, with its rescaled mode, answers then)."""
        circ = self.batch_circuit()
        assert circ is not None
        if isinstance(circ, Circuit) and circ.hard:
            return self._evaluate_groups(circ, lam, states, n)
        tables = circ.bind(()) if isinstance(circ, Circuit) else None
        out = None
        for lo in range(0, n, CIRCUIT_CHUNK):  # chunks keep the intermediate tables in cache
            hi = min(n, lo + CIRCUIT_CHUNK)
            part = lam if n <= CIRCUIT_CHUNK else np.ascontiguousarray(lam[:, lo:hi])
            if tables is None:
                q, f = circ.evaluate(part, states[:, lo:hi])  # type: ignore[union-attr]
            else:
                q, f = circ.run(part, tables)  # type: ignore[union-attr]
            if not f.min() > TINY:
                return None
            if tables is not None:
                q /= f
            if n <= CIRCUIT_CHUNK:
                return q
            if out is None:
                out = np.empty((q.shape[0], n))
            out[:, lo:hi] = q
        return out

    def _evaluate_groups(self, circ: Circuit, lam: np.ndarray, states: np.ndarray, n: int) -> np.ndarray | None:
        """A circuit whose tables are bound per tuple of hard states (the batch plan when
        hard evidence as λ would be too large): one pass per tuple over its rows; ``None``
        (the junction tree) with more than one tuple per :data:`GROUP_ROWS` rows."""
        key = np.ravel_multi_index(tuple(states), self._hard_cards)
        uniq, inverse = np.unique(key, return_inverse=True)
        if uniq.size > 1 + n // GROUP_ROWS:
            return None
        out = np.empty((circ.n_rows, n))
        for j, u in enumerate(uniq.tolist()):
            tables = circ.bind(tuple(int(a) for a in np.unravel_index(u, self._hard_cards)))
            rows = np.flatnonzero(inverse == j)
            for lo in range(0, rows.size, CIRCUIT_CHUNK):
                r = rows[lo:lo + CIRCUIT_CHUNK]
                q, f = circ.run(np.ascontiguousarray(lam[:, r]), tables)
                if not f.min() > TINY:
                    return None
                out[:, r] = q / f
        return out

    # -- batch ---------------------------------------------------------------------
    def batch(self, batch: EvidenceBatch) -> dict[str, np.ndarray]:
        n = int(batch.size)
        if n == 0:
            return {node.name: np.empty((0, node.cardinality)) for node in self.model.nodes}
        lam, hard_states = self._batch_buffer(batch, n)
        if self.batch_circuit() is not None:
            q = self._evaluate_batch(lam, hard_states, n)
            if q is not None:
                self.last_path = COMPILED
                return {name: (q if mine else lam)[a:b].T for name, mine, a, b in self._batch_rows}
        self.last_path = JUNCTION_TREE
        lams = [lam[a:b] for a, b in self._lam_bounds]
        if n <= CHUNK:
            p = self._run(lams, n, 0, n)
        else:
            # chunks keep the intermediate tables in cache
            p = np.empty((self.n_rows, n))
            for lo in range(0, n, CHUNK):
                hi = min(n, lo + CHUNK)
                p[:, lo:hi] = self._run([np.ascontiguousarray(lam[:, lo:hi]) for lam in lams], hi - lo, lo, n)
        assert p is not None
        return {name: p[a:b].T for name, a, b in self.node_rows}

    def _batch_buffer(self, batch: EvidenceBatch, n: int) -> tuple[np.ndarray, np.ndarray]:
        """A batch's λ, checked, as one ``(L, n)`` buffer (column i is row i's λ vector,
        as :meth:`_single_buffer` stacks it), and the hard nodes' state indices. The
        checks run on all nodes of a kind at once; :meth:`_batch_error` names the node
        and rows when one fails."""
        lam = np.empty((self._lam_size, n))
        states = np.zeros((0, n), dtype=np.intp)
        if self.hard_names:
            try:
                raw = np.array([batch.hard[name] for name in self.hard_names])
            except (TypeError, ValueError):
                raw = None
            if raw is None or raw.shape != (len(self.hard_names), n) or raw.dtype.kind not in "iu" \
                    or not (raw.astype(np.uint64) < self._hard_cards_col).all():
                self._batch_error(batch, n)
            lam[:self._hard_end] = raw[self._hard_owner] == self._hard_state_col  # the one-hot columns
            states = raw.astype(np.intp, copy=False)  # any integer dtype: index arithmetic stays integral
        for g, k, pos, where in self._soft_groups:
            try:
                arr = np.array([batch.soft[self.soft_names[i]] for i in pos], dtype=float)
            except (TypeError, ValueError):
                arr = None
            if arr is None or arr.shape != (g, n, k):
                self._batch_error(batch, n)
            arr = np.ascontiguousarray(arr.transpose(0, 2, 1))  # (nodes, k, n): long inner loops
            peak = arr.max(axis=1, keepdims=True)
            if not (arr.min() >= 0.0 and peak.min() > 0.0 and peak.max() < np.inf):
                self._batch_error(batch, n)
            if self._uniform:
                np.divide(arr, peak, out=lam[where].reshape(g, k, n))
            else:
                lam[where] = (arr / peak).reshape(g * k, n)
        return lam, states

    def _batch_error(self, batch: EvidenceBatch, n: int) -> NoReturn:
        """Raise the error that names the first bad node of a batch and its rows."""
        for name, k in zip(self.hard_names, self._hard_cards):
            raw = np.asarray(batch.hard[name])
            if raw.shape != (n,) or not (np.issubdtype(raw.dtype, np.integer)):
                raise EvidenceError(
                    f"hard evidence on '{name}' must be an integer array of shape ({n},), "
                    f"got {raw.dtype} {raw.shape}")
            bad = np.flatnonzero((raw < 0) | (raw >= k))
            if bad.size:
                raise EvidenceError(
                    f"hard evidence on '{name}': state index out of range 0..{k - 1} "
                    f"in row(s) {', '.join(map(str, bad[:20].tolist()))}")
        for name, k in zip(self.soft_names, self._soft_cards):
            try:
                arr = np.asarray(batch.soft[name], dtype=float)
            except (TypeError, ValueError):
                raise EvidenceError(f"soft evidence on '{name}' is not an array of numbers") from None
            if arr.shape != (n, k):
                raise EvidenceError(
                    f"soft evidence on '{name}' has shape {arr.shape}, expected ({n}, {k}) "
                    f"(the node has {k} states)")
            peak = arr.max(axis=1)
            bad = np.flatnonzero(~np.isfinite(peak) | ~(arr.min(axis=1) >= 0))
            if bad.size:
                raise EvidenceError(
                    f"soft evidence on '{name}' must be finite and non-negative: row(s) "
                    f"{', '.join(map(str, bad[:20].tolist()))}")
            bad = np.flatnonzero(~(peak > 0))
            if bad.size:
                raise EvidenceError(
                    f"soft evidence on '{name}' is all zero (no state possible) in row(s) "
                    f"{', '.join(map(str, bad[:20].tolist()))}")
        raise EvidenceError("invalid evidence batch")  # pragma: no cover - a check above raised


def _count(options: Mapping[str, Any], name: str, default: int) -> int:
    value = options.get(name, default)
    if isinstance(value, bool) or not isinstance(value, (int, np.integer)) or value < 1:
        raise InputError(f"option '{name}' of engine 'exact' must be a positive whole number, got {value!r}")
    return int(value)


def _flag(options: Mapping[str, Any], name: str, default: bool) -> bool:
    value = options.get(name, default)
    if not isinstance(value, (bool, np.bool_)):
        raise InputError(f"option '{name}' of engine 'exact' must be true or false, got {value!r}")
    return bool(value)


class ExactEngine(TemporalFilter, InferenceEngine):
    """Exact posterior marginals by a junction tree compiled per evidence pattern.

    A temporal network (:mod:`bayesarb.temporal`) is filtered: each ``posteriors``
    call is one tick, one static query on the slice whose ``@prev`` soft evidence is
    the last tick's joint over the carried nodes; ``reset()`` starts an episode.

    Options:
        merge_limit: neighbouring cliques whose union table has at most this many
            entries are merged (fewer, larger steps; default 1024).
        max_clique: refuse networks whose largest clique table exceeds this
            (default 2**24 entries).
        cache: reuse the compiled plan of an evidence pattern (default ``True``;
            ``False`` recompiles on every query, which only benchmarks want).
        compiled: answer through the pattern's compiled plan (the network polynomial
            and its derivatives: :mod:`bayesarb_exact._factored` where it splits into
            independent factors, else one :mod:`bayesarb_exact._circuit`) when it has
            one (default ``True``); ``False`` always uses the junction tree.
        circuit_limit: a pattern gets a circuit only when its constant tables hold at
            most this many entries in all (default 2**18); larger ones, and queries
            whose P(evidence) is below :data:`TINY`, go to the junction tree.
    """

    name = "exact"
    exact = True
    temporal = True

    _OPTIONS = ("merge_limit", "max_clique", "cache", "compiled", "circuit_limit")

    def __init__(self, model: BayesianNetwork, **options: Any) -> None:
        unknown = sorted(set(options) - set(self._OPTIONS))
        if unknown:
            raise UnknownNameError("option of engine 'exact'", unknown[0], self._OPTIONS)
        super().__init__(model, **options)
        self.merge_limit = _count(options, "merge_limit", 1024)
        self.max_clique = _count(options, "max_clique", 2**24)
        self.cache = _flag(options, "cache", True)
        self.compiled = _flag(options, "compiled", True)
        self.circuit_limit = _count(options, "circuit_limit", CIRCUIT_LIMIT)
        self._last: Plan | None = None
        self._trees: list[Structure] | None = None
        self.structure: Structure = build_structure(model, self.merge_limit, self.max_clique)
        self._plans: dict[tuple[frozenset[str], frozenset[str]], Plan] = {}
        self._alias: dict[tuple[tuple[str, ...], tuple[str, ...]], Plan] = {}

    def circuit_structures(self, model: BayesianNetwork | None = None) -> list[Structure]:
        """The junction trees compiled circuits are built on: the engine's own, and its
        model's at the larger merge limits of :data:`CIRCUIT_MERGES` (built once); for
        another ``model`` (a core sub-network) those of that model."""
        if model is not None and model is not self.model:
            return self._trees_of(model)
        if self._trees is None:
            self._trees = self._trees_of(self.model, self.structure)
        return self._trees

    def _trees_of(self, model: BayesianNetwork, own: Structure | None = None) -> list[Structure]:
        trees = [own if own is not None else build_structure(model, self.merge_limit, self.max_clique)]
        for limit in CIRCUIT_MERGES:
            if limit > self.merge_limit:
                tree = build_structure(model, limit, self.max_clique)
                if all(tree.cliques != t.cliques for t in trees):
                    trees.append(tree)
        return trees

    # -- plans ---------------------------------------------------------------------
    def plan(self, hard: Sequence[str] = (), soft: Sequence[str] = ()) -> Plan:
        """The (cached) plan for hard evidence on ``hard`` and soft evidence on ``soft``."""
        known = self.model.index
        for name in list(hard) + list(soft):
            if name not in known:
                raise UnknownNameError("evidence node", str(name), known, file=self.model.source)
        both = set(hard) & set(soft)
        if both:
            raise EvidenceError(
                f"node '{sorted(both)[0]}' has both hard and soft evidence; give one of them")
        key = (frozenset(hard), frozenset(soft))
        plan = self._plans.get(key) if self.cache else None
        if plan is None:
            plan = Plan(self, sorted(hard, key=known.__getitem__), sorted(soft, key=known.__getitem__))
            if self.cache:
                self._plans[key] = plan
        return plan

    def plan_for(self, evidence: Evidence | EvidenceBatch | None) -> Plan:
        """The plan an evidence object (single or batch) would use."""
        if evidence is None:
            return self.plan()
        return self.plan(list(evidence.hard), list(evidence.soft))

    def clear_cache(self) -> None:
        self._plans.clear()
        self._alias.clear()

    @property
    def cached_plans(self) -> int:
        return len(self._plans)

    # -- queries -------------------------------------------------------------------
    def posteriors(self, evidence: Evidence | None = None) -> dict[str, np.ndarray]:
        """Posterior marginal of every node; hard-evidence nodes come out one-hot. On a
        temporal network, one tick of the filter (the slice's nodes)."""
        if self.model.temporal is not None:
            return self.filter_tick(evidence)
        return self._static_posteriors(evidence)

    def marginals(self, evidence: Evidence | None, nodes: Sequence[str]) -> dict[str, np.ndarray]:
        """The posteriors of ``nodes`` only, from the same query as :meth:`posteriors`
        (the other marginals are not handed out). A temporal network's tick needs the
        whole slice, so there it is :meth:`posteriors` narrowed to ``nodes``."""
        if self.model.temporal is not None:
            return super().marginals(evidence, nodes)
        return self._static_posteriors(evidence, nodes if nodes.__class__ is tuple else tuple(nodes))

    def _static_posteriors(self, evidence: Evidence | None = None,
                           nodes: tuple[str, ...] | None = None) -> dict[str, np.ndarray]:
        if evidence is None:
            hard: Mapping[str, Any] = {}
            soft: Mapping[str, Any] = {}
        else:
            hard, soft = evidence.hard, evidence.soft
        key = (tuple(hard), tuple(soft))
        plan = self._alias.get(key)
        if plan is None:
            plan = self.plan(key[0], key[1])
            if self.cache:
                self._alias[key] = plan
        self._last = plan
        return plan.single(hard, soft, nodes)

    def posteriors_batch(self, batch: EvidenceBatch) -> dict[str, np.ndarray]:
        """Posteriors for many rows, ``node -> (n, k)``, vectorized over the rows.

        Raises :class:`ImpossibleEvidenceError` naming every row whose evidence has
        probability zero.
        """
        if not isinstance(batch, EvidenceBatch):
            raise InputError(f"posteriors_batch needs an EvidenceBatch, got {type(batch).__name__}")
        if self.model.temporal is not None:
            raise InputError(f"network '{self.model.name}' is temporal: its ticks depend on each other, so it "
                             "is filtered one tick at a time (posteriors() per tick, `infer --sequence`)")
        plan = self.plan_for(batch)
        self._last = plan
        return plan.batch(batch)

    @property
    def metadata(self) -> dict[str, Any]:
        """Name, exactness and options, and which path answered the last query:
        ``"path"`` is ``"compiled circuit"`` or ``"junction tree"`` (``None`` before any)."""
        last = self._last
        return {**super().metadata, "compiled": self.compiled, "circuit_limit": self.circuit_limit,
                "path": None if last is None else last.last_path}
