"""The junction tree of a model and the compiled contraction program of one evidence
pattern.

Structure (once per model): moralise the DAG, eliminate greedily by min-fill (ties by
the smallest clique table), keep the maximal elimination cliques, join them by a
maximum-weight spanning tree on separator sizes (a junction tree, since the triangulated
graph is chordal), and give each CPT to the smallest clique holding its family.

Program (once per evidence pattern): Shafer-Shenoy message passing, collect then
distribute. A message whose sending side holds no evidence does not depend on the
query, so it is evaluated at compile time (and dropped when it is all ones); the clique
potential and every constant message into a clique are fused into one constant tensor,
pre-summed over variables nothing dynamic needs. What is left is a short list of
dynamic steps, each "broadcast-multiply the evidence-dependent factors, then contract
with one constant tensor" (a BLAS matmul when it can be).

Arrays are batch-last: a factor over variables (u, v) for n evidence rows has shape
``(k_u, k_v, n)`` with the variables in ascending id order, so a factor's axes are
always a subsequence of a product's axes and lining them up is a free reshape, and the
elementwise work runs over the contiguous batch axis.
"""

from __future__ import annotations

import math
from collections.abc import Iterable, Sequence
from dataclasses import dataclass, field
from typing import Any

import networkx as nx
import numpy as np

from bayesarb.bayesnet import BayesianNetwork
from bayesarb.errors import ModelError

__all__ = ["Structure", "Program", "Step", "build_structure", "compile_program"]

_LETTERS = "abcdefghijklmnopqrstuvwxyABCDEFGHIJKLMNOPQRSTUVWXY"
_BATCH = "z"

Vars = tuple[int, ...]


@dataclass
class Structure:
    """The junction tree of one model (independent of evidence)."""

    cards: tuple[int, ...]
    cliques: list[Vars]
    adjacency: list[list[int]]
    potentials: list[np.ndarray]
    root: int
    preorder: list[int]
    parent: list[int]
    home: list[int]  # the smallest clique holding each variable (where evidence enters)
    places: list[tuple[str, Any, Vars]]  # ("clique", c, vars) or ("sep", (i, j), vars)
    offsets: list[int]  # per variable: first row in the stacked marginals
    total_states: int

    def sep(self, i: int, j: int) -> Vars:
        s = set(self.cliques[i]) & set(self.cliques[j])
        return tuple(sorted(s))

    def size(self, variables: Iterable[int]) -> int:
        return math.prod(self.cards[v] for v in variables)

    @property
    def largest_clique(self) -> int:
        return max(self.size(c) for c in self.cliques)


def _letters(groups: Sequence[tuple[Vars, bool]], out: Vars, out_batch: bool) -> str:
    mapping: dict[int, str] = {}

    def lab(variables: Vars, batched: bool) -> str:
        s = ""
        for v in variables:
            if v not in mapping:
                if len(mapping) >= len(_LETTERS):
                    raise ModelError("a clique has more than 50 variables: too large for exact inference")
                mapping[v] = _LETTERS[len(mapping)]
            s += mapping[v]
        return s + (_BATCH if batched else "")

    ins = [lab(v, b) for v, b in groups]
    return ",".join(ins) + "->" + lab(out, out_batch)


def _contract_const(factors: Sequence[tuple[np.ndarray, Vars]], out: Vars) -> np.ndarray:
    """Multiply constant factors and sum to ``out`` (compile time only)."""
    subs = _letters([(v, False) for _, v in factors], out, False)
    return np.einsum(subs, *[a for a, _ in factors])


def _min_fill_order(graph: nx.Graph, cards: Sequence[int]) -> list[set[int]]:
    """Greedy min-fill elimination; returns the elimination cliques."""
    g = {v: set(graph.neighbors(v)) for v in graph.nodes}
    cliques: list[set[int]] = []
    while g:
        best = None
        for v, nb in g.items():
            nbl = sorted(nb)
            fill = sum(1 for a in range(len(nbl)) for b in range(a + 1, len(nbl)) if nbl[b] not in g[nbl[a]])
            weight = math.prod(cards[u] for u in nb) * cards[v]
            key = (fill, weight, v)
            if best is None or key < best[0]:
                best = (key, v)
        assert best is not None
        v = best[1]
        nb = g.pop(v)
        cliques.append(nb | {v})
        for a in nb:
            g[a].discard(v)
            g[a] |= nb - {a}
    return cliques


def build_structure(model: BayesianNetwork, merge_limit: int = 1024, max_clique: int = 2**24) -> Structure:
    """Triangulate, build and calibrate-ready junction tree of ``model``."""
    index = model.index
    cards = tuple(n.cardinality for n in model.nodes)
    moral: nx.Graph[int] = nx.Graph()
    moral.add_nodes_from(range(len(cards)))
    for n in model.nodes:
        fam = [index[p] for p in n.parents] + [index[n.name]]
        moral.add_edges_from((a, b) for i, a in enumerate(fam) for b in fam[i + 1:])
    elim = _min_fill_order(moral, cards)
    elim.sort(key=len, reverse=True)
    maximal: list[set[int]] = []
    for clique in elim:
        if not any(clique <= m for m in maximal):
            maximal.append(clique)

    # junction tree: maximum spanning tree on separator sizes (empty separators join
    # the components of a disconnected network into one tree)
    jt: nx.Graph[int] = nx.Graph()
    jt.add_nodes_from(range(len(maximal)))
    for i in range(len(maximal)):
        for j in range(i + 1, len(maximal)):
            jt.add_edge(i, j, weight=len(maximal[i] & maximal[j]))
    tree = nx.maximum_spanning_tree(jt) if len(maximal) > 1 else jt
    members: dict[int, set[int]] = {i: set(c) for i, c in enumerate(maximal)}
    nbrs: dict[int, set[int]] = {i: set(tree.neighbors(i)) for i in tree.nodes}

    def size(vs: set[int]) -> int:
        return math.prod(cards[v] for v in vs)

    # merging neighbours into one clique trades a few larger tables for fewer steps
    while True:
        best = None
        for a in nbrs:
            for b in nbrs[a]:
                if a < b:
                    s = size(members[a] | members[b])
                    if s <= merge_limit and (best is None or s < best[0]):
                        best = (s, a, b)
        if best is None:
            break
        _, a, b = best
        members[a] |= members.pop(b)
        for c in nbrs.pop(b):
            if c != a:
                nbrs[c].discard(b)
                nbrs[c].add(a)
                nbrs[a].add(c)
        nbrs[a].discard(b)

    ids = sorted(members)
    remap = {old: new for new, old in enumerate(ids)}
    cliques = [tuple(sorted(members[i])) for i in ids]
    adjacency = [sorted(remap[j] for j in nbrs[i]) for i in ids]
    biggest = max(size(set(c)) for c in cliques)
    if biggest > max_clique:
        raise ModelError(
            f"network '{model.name}' is too densely connected for exact inference: its largest "
            f"clique table has {biggest} entries (limit {max_clique})",
            file=model.source,
        )

    potentials = [np.ones(tuple(cards[v] for v in c)) for c in cliques]
    for n in model.nodes:
        family = tuple(index[p] for p in n.parents) + (index[n.name],)
        host = min((c for c in range(len(cliques)) if set(family) <= set(cliques[c])),
                   key=lambda c: (size(set(cliques[c])), c))
        subs = _letters([(cliques[host], False), (family, False)], cliques[host], False)
        potentials[host] = np.einsum(subs, potentials[host], n.cpt)
    for p in potentials:
        p.setflags(write=False)

    root = max(range(len(cliques)), key=lambda c: (len(adjacency[c]), size(set(cliques[c]))))
    preorder, parent = [], [-1] * len(cliques)
    stack = [root]
    seen = {root}
    while stack:
        c = stack.pop()
        preorder.append(c)
        for d in adjacency[c]:
            if d not in seen:
                seen.add(d)
                parent[d] = c
                stack.append(d)

    home = [min((c for c in range(len(cliques)) if v in cliques[c]),
                key=lambda c: (size(set(cliques[c])), c)) for v in range(len(cards))]

    # where each marginal is read: the smallest clique or separator holding the node
    candidates: list[tuple[int, int, str, Any, Vars]] = []
    for c, vs in enumerate(cliques):
        candidates.append((size(set(vs)), 1, "clique", c, vs))
    for c in range(len(cliques)):
        if parent[c] >= 0:
            sep = tuple(sorted(set(cliques[c]) & set(cliques[parent[c]])))
            if sep:
                candidates.append((size(set(sep)), 0, "sep", (c, parent[c]), sep))
    chosen: dict[Any, tuple[str, Any, list[int]]] = {}
    for v in range(len(cards)):
        best_c = min((cand for cand in candidates if v in cand[4]), key=lambda t: (t[0], t[1]))
        key = (best_c[2], best_c[3])
        chosen.setdefault(key, (best_c[2], best_c[3], []))[2].append(v)
    places: list[tuple[str, Any, Vars]] = []
    offsets = [0] * len(cards)
    row = 0
    for kind, where, held in chosen.values():
        vs_t = tuple(sorted(held))
        places.append((kind, where, vs_t))
        for v in vs_t:
            offsets[v] = row
            row += cards[v]
    return Structure(cards, cliques, adjacency, potentials, root, preorder, parent, home,
                     places, offsets, row)


@dataclass
class Step:
    """One dynamic step: multiply evidence-dependent factors into ``D``, then either
    ``W @ D`` (``W`` built at compile time; its rows are split over several outputs)
    or an einsum of one constant with ``D``, or (``kind == "mul"``) the plain product."""

    refs: tuple[int, ...]                # slots of the dynamic factors
    shapes: tuple[tuple[int, ...], ...]  # each factor's view in D's axes (batch = -1)
    kind: str                            # "matmul" | "einsum" | "mul" | "product"
    const: np.ndarray | None             # W, the einsum constant, or the mul constant
    subs: str
    d_size: int
    # (slot, first row, end row, result shape (batch = -1), is a message, post-factor
    # slots, their shapes, M or None): result * post factors, then M @ result
    outs: list[tuple[Any, ...]]
    flops: int = 0


@dataclass
class Program:
    """The compiled computation for one evidence pattern."""

    evidence_vars: tuple[int, ...]
    steps: list[Step]
    n_slots: int
    # per marginal place: ("const", stacked marginals) or ("slot", slot, matrix or None)
    outputs: list[tuple[Any, ...]]
    flops_per_row: int = 0
    info: dict[str, Any] = field(default_factory=dict)


#: A ``W @ D`` step is used when W has at most this many entries per entry of the
#: einsum it replaces (and |D| is small); it turns the step into one BLAS call.
_W_RATIO = 4
_W_MAX_D = 2048


def compile_program(st: Structure, evidence_vars: Sequence[int]) -> Program:
    """Compile message passing for evidence on ``evidence_vars`` (λ slots in that order)."""
    ev = tuple(evidence_vars)
    lam_at: dict[int, list[int]] = {}
    for slot, v in enumerate(ev):
        lam_at.setdefault(st.home[v], []).append(slot)
    steps: list[Step] = []
    next_slot = [len(ev)]

    def new_slot() -> int:
        next_slot[0] += 1
        return next_slot[0] - 1

    # the product of all λ of one clique, computed once when several steps use it
    lam_ref: dict[int, tuple[int, Vars]] = {}
    for c, slots in lam_at.items():
        if len(slots) == 1:
            lam_ref[c] = (slots[0], (ev[slots[0]],))
    pending_products = {c: slots for c, slots in lam_at.items() if len(slots) > 1}

    def lam_factor(i: int) -> list[tuple[int, Vars]]:
        if i in lam_ref:
            return [lam_ref[i]]
        if i not in pending_products:
            return []
        slots = pending_products.pop(i)
        d_vars = tuple(sorted(ev[s] for s in slots))
        shapes = tuple(tuple(st.cards[v] if v == ev[s] else 1 for v in d_vars) + (-1,) for s in slots)
        out = new_slot()
        steps.append(Step(tuple(slots), shapes, "product", None, "", st.size(d_vars),
                          [(out, 0, 0, tuple(st.cards[v] for v in d_vars) + (-1,), False, (), (), None)],
                          flops=st.size(d_vars) * len(slots)))
        lam_ref[i] = (out, d_vars)
        return [lam_ref[i]]

    # message (i, j): ("ones",) | ("const", array over sep) | ("slot", slot)
    msgs: dict[tuple[int, int], tuple[Any, ...]] = {}

    def gather(i: int, exclude: int) -> tuple[list[tuple[np.ndarray, Vars]], list[tuple[int, Vars]]]:
        consts = [(st.potentials[i], st.cliques[i])]
        dyn = list(lam_factor(i))
        for k in st.adjacency[i]:
            if k == exclude:
                continue
            m = msgs[(k, i)]
            if m[0] == "const":
                consts.append((m[1], st.sep(k, i)))
            elif m[0] == "slot":
                dyn.append((m[1], st.sep(k, i)))
        return consts, dyn

    def make(i: int, exclude: int, out_vars: Vars, message: bool,
             marg: np.ndarray | None = None) -> tuple[Any, ...]:
        consts, dyn = gather(i, exclude)
        if not dyn:
            arr = _contract_const(consts, out_vars)
            if message and np.all(arr == 1.0):
                return ("ones",)
            return ("const", arr)
        # factors over kept variables only multiply after the sum ("post"); the others
        # are multiplied into D and summed against the constant
        out_set = set(out_vars)
        pre = [f for f in dyn if not set(f[1]) <= out_set]
        post = [f for f in dyn if set(f[1]) <= out_set]
        out_shape = tuple(st.cards[v] for v in out_vars) + (-1,)
        post_refs = tuple(r for r, _ in post)
        post_shapes = tuple(tuple(st.cards[v] if v in vs else 1 for v in out_vars) + (-1,) for _, vs in post)
        slot = new_slot()
        out_size = st.size(out_vars)
        post_flops = out_size * len(post) + (0 if marg is None else marg.size)
        if not pre:
            const = _contract_const(consts, out_vars)
            covered = set().union(*[set(v) for _, v in post]) == out_set
            if marg is not None and covered:
                # M @ (const * D) == (M * const) @ D: one matmul, groupable with others on D
                w = np.ascontiguousarray(marg * const.reshape(1, -1))
                steps.append(Step(post_refs, post_shapes, "matmul", w, "", out_size,
                                  [(slot, 0, w.shape[0], (w.shape[0], -1), message, (), (), None)],
                                  flops=out_size * (len(post) - 1) + w.size))
                return ("slot", slot)
            steps.append(Step(post_refs, post_shapes, "mul", const.reshape(const.shape + (1,)), "", out_size,
                              [(slot, 0, 0, out_shape, message, (), (), marg)], flops=post_flops))
            return ("slot", slot)
        d_vars: Vars = tuple(sorted(set().union(*[set(v) for _, v in pre])))
        keep = out_set | set(d_vars)
        c_vars = tuple(v for v in st.cliques[i] if v in keep)
        const = _contract_const(consts, c_vars)
        shapes = tuple(tuple(st.cards[v] if v in vs else 1 for v in d_vars) + (-1,) for _, vs in pre)
        d_size = st.size(d_vars)
        full = st.size(set(c_vars) | set(d_vars))
        flops = d_size * (len(pre) - 1) + post_flops
        fold = marg if not post else None  # M folds into W only when nothing follows the sum
        rows = out_size if fold is None else fold.shape[0]
        after = marg if post else None
        if d_size <= _W_MAX_D and rows * d_size <= max(_W_RATIO * full, 4096):
            # W[o, d] = sum of the constant over everything consistent with (o, d)
            primes = tuple(-1 - v for v in d_vars)
            eye = np.eye(d_size).reshape(tuple(st.cards[v] for v in d_vars) * 2)
            subs = _letters([(c_vars, False), (d_vars + primes, False)], out_vars + primes, False)
            w = np.einsum(subs, const, eye).reshape(out_size, d_size)
            if fold is not None:
                w = fold @ w
            shape = out_shape if fold is None else (rows, -1)
            steps.append(Step(tuple(r for r, _ in pre), shapes, "matmul", np.ascontiguousarray(w), "",
                              d_size, [(slot, 0, rows, shape, message, post_refs, post_shapes, after)],
                              flops=flops + rows * d_size))
        else:
            subs = _letters([(c_vars, False), (d_vars, True)], out_vars, True)
            steps.append(Step(tuple(r for r, _ in pre), shapes, "einsum", const, subs, d_size,
                              [(slot, 0, 0, out_shape, message, post_refs, post_shapes, marg)],
                              flops=flops + full))
        return ("slot", slot)

    for c in reversed(st.preorder):  # collect
        p = st.parent[c]
        if p >= 0:
            sep = st.sep(c, p)
            # an empty separator carries only a scale factor, which the per-node
            # normalisation removes anyway
            msgs[(c, p)] = make(c, p, sep, True) if sep else ("ones",)
    for c in st.preorder:  # distribute
        for d in st.adjacency[c]:
            if d != st.parent[c]:
                sep = st.sep(c, d)
                msgs[(c, d)] = make(c, d, sep, True) if sep else ("ones",)

    outputs: list[tuple[Any, ...]] = []
    for kind, where, vs in st.places:
        if kind == "clique":
            marg = None if len(vs) == 1 else _marginals_matrix(st, vs, vs)
            res = make(where, -1, vs, False, marg)
            if res[0] == "const":
                arr = res[1].reshape(-1)
                outputs.append(("const", arr if marg is None else marg @ arr))
            else:
                outputs.append(("slot", res[1], None))
            continue
        i, j = where
        a, b = msgs[(i, j)], msgs[(j, i)]
        sep = st.sep(i, j)
        marg = None if sep == vs and len(vs) == 1 else _marginals_matrix(st, sep, vs)
        parts_c = [(m[1], sep) for m in (a, b) if m[0] == "const"]
        parts_d = [m[1] for m in (a, b) if m[0] == "slot"]
        if not parts_d:
            ones = np.ones(tuple(st.cards[v] for v in sep))
            arr = _contract_const(parts_c or [(ones, sep)], sep).reshape(-1)
            outputs.append(("const", arr if marg is None else marg @ arr))
            continue
        shape = tuple(st.cards[v] for v in sep) + (-1,)
        slot = new_slot()
        const = None
        if parts_c:
            const = _contract_const(parts_c, sep)
            const = const.reshape(const.shape + (1,))
        steps.append(Step(tuple(parts_d), (shape,) * len(parts_d), "mul", const, "", st.size(sep),
                          [(slot, 0, 0, shape, False, (), (), marg)], flops=st.size(sep) * 2))
        outputs.append(("slot", slot, None))

    steps = _group(steps)
    prog = Program(ev, steps, next_slot[0], outputs)
    prog.flops_per_row = sum(s.flops for s in steps)
    prog.info = {
        "dynamic_steps": len(steps),
        "constant_messages": sum(1 for m in msgs.values() if m[0] != "slot"),
        "messages": len(msgs),
    }
    return prog


def _group(steps: list[Step]) -> list[Step]:
    """Stack ``W @ D`` steps that share the same ``D`` into one matmul.

    A later step with the same dynamic inputs can run where the first one runs when
    its post-factors already exist there too.
    """
    out: list[Step] = []
    first: dict[tuple[int, ...], tuple[int, Step]] = {}
    made_at: dict[int, int] = {}  # slot -> index in ``out`` of the step that writes it
    for s in steps:
        lead = first.get(s.refs) if s.kind == "matmul" else None
        if lead is not None:
            pos, step = lead
            needs = [r for o in s.outs for r in o[5]]
            if all(made_at.get(r, -1) < pos for r in needs):
                assert step.const is not None and s.const is not None
                base = step.const.shape[0]
                step.const = np.ascontiguousarray(np.vstack([step.const, s.const]))
                for slot, a, b, *rest in s.outs:
                    step.outs.append((slot, a + base, b + base, *rest))
                    made_at[slot] = pos
                step.flops += s.flops
                continue
        out.append(s)
        for o in s.outs:
            made_at[o[0]] = len(out) - 1
        if s.kind == "matmul" and s.refs not in first:
            first[s.refs] = (len(out) - 1, s)
    return out


def _marginals_matrix(st: Structure, table_vars: Vars, vs: Vars) -> np.ndarray:
    """0/1 matrix mapping a flattened table over ``table_vars`` to the stacked marginals
    of ``vs`` (a subset of ``table_vars``)."""
    shape = tuple(st.cards[v] for v in table_vars)
    grid = np.indices(shape).reshape(len(table_vars), -1)
    rows = []
    for v in vs:
        block = np.zeros((st.cards[v], grid.shape[1]))
        block[grid[table_vars.index(v)], np.arange(grid.shape[1])] = 1.0
        rows.append(block)
    return np.vstack(rows)
