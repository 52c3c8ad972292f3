"""Vectorized behavior-network dynamics.

Both dynamics turn the network's :class:`~bayesarb.behaviornet.LinkGraph` into sparse
matrices once, when the network is built; a tick is then a handful of sparse
matrix-vector products and gathers over link arrays, whatever the network's size.

``maes`` (:class:`MaesNetwork`) follows DESIGN §4 term by term. ``min-cho``
(:class:`MinChoNetwork`) reads the paper's equations 1–5 literally. Every
interpretation is listed in ``docs/behavior-network.md``; the ones a reader of the code
needs are repeated where they are made.
"""

from __future__ import annotations

import math
import sys
from collections.abc import Collection, Iterator, Mapping
from typing import ClassVar

import numpy as np
import scipy.sparse as sp

from bayesarb.behaviornet import BehaviorNetworkSpec
from bayesarb.errors import InputError, UnknownNameError
from bayesarb.interfaces import BehaviorNetwork, TickRecord

__all__ = ["MaesNetwork", "MinChoNetwork", "TIE_TOLERANCE", "THETA_DECAY", "select", "theta_floor"]

#: Activations closer than this (relative to the best) count as tied; ties go to the
#: module whose (behavior, name) sorts first. Float sums in a different module order may differ in
#: the last bits, so an exact comparison would make the winner depend on file order.
TIE_TOLERANCE = 1e-9
#: θ ← THETA_DECAY · θ at a tick where nothing qualifies (the paper's equation 5).
THETA_DECAY = 0.9

#: Networks with fewer modules than this step on Python floats (``MaesNetwork``): numpy
#: sums fewer than eight values in order, so the small path gives the same floats.
_SMALL = 8

_COMPONENT_KEYS = (
    "previous", "state", "goals", "protected", "backward", "forward", "conflictor",
    "sum", "clipped", "decay_factor", "decayed", "bias", "activation", "carried",
)


def select(
    activation: np.ndarray, executable: np.ndarray, theta: float, name_rank: np.ndarray
) -> int | None:
    """Index of the selected module, or ``None``: among executable modules with
    ``α ≥ θ`` the highest; ties (within :data:`TIE_TOLERANCE`) go to the first name.
    ``α ≥ θ`` holds within the same tolerance: float sums in another order must not
    decide whether a module reaches θ."""
    qualifies = executable & (activation >= theta_floor(theta))
    if not qualifies.any():
        return None
    best = float(activation[qualifies].max())
    tied = qualifies & (activation >= best - TIE_TOLERANCE * max(1.0, abs(best)))
    candidates = np.flatnonzero(tied)
    return int(candidates[np.argmin(name_rank[candidates])])


def theta_floor(theta: float) -> float:
    """The smallest activation that counts as reaching ``θ`` (θ less the tie tolerance)."""
    return theta - TIE_TOLERANCE * max(1.0, abs(theta))


class _LazyComponents(Mapping):
    """``module -> {component: value}``, built from the tick's arrays only when read,
    so a tick of a large network does not pay for thousands of small dicts."""

    def __init__(self, names: list[str], index: dict[str, int], arrays: dict[str, np.ndarray]) -> None:
        self._names = names
        self._index = index
        self._arrays = arrays
        self._cache: dict[str, dict[str, float]] = {}

    def __getitem__(self, module: str) -> dict[str, float]:
        row = self._cache.get(module)
        if row is None:
            i = self._index[module]  # KeyError for an unknown module, as a dict would
            row = {k: float(a[i]) for k, a in self._arrays.items()}
            self._cache[module] = row
        return row

    def __iter__(self) -> Iterator[str]:
        return iter(self._names)

    def __len__(self) -> int:
        return len(self._names)

    def __repr__(self) -> str:
        return f"<components of {len(self._names)} modules: {', '.join(self._arrays)}>"


def _inverse(counts: np.ndarray) -> np.ndarray:
    """1/count, and 0 where the count is 0 (an empty sum contributes nothing)."""
    out = np.zeros(counts.shape, dtype=float)
    nz = counts > 0
    out[nz] = 1.0 / counts[nz]
    return out


def _matvec(mat: tuple[tuple[tuple[int, float], ...], ...], x: list[float]) -> list[float]:
    """A CSR matrix (rows of ``(column, value)`` in stored order) times ``x``, summed as
    scipy sums: each row from 0, in stored order."""
    out = []
    for row in mat:
        acc = 0.0
        for j, a in row:
            acc += a * x[j]
        out.append(acc)
    return out


class _SparseDynamics(BehaviorNetwork):
    """Shared set-up (incidence matrices, link arrays), input checks and selection."""

    name: ClassVar[str] = ""

    def __init__(self, spec: BehaviorNetworkSpec) -> None:
        super().__init__(spec)
        self.names = [m.name for m in spec.modules]
        self.index = {n: i for i, n in enumerate(self.names)}
        self.n = len(self.names)
        self.props = sorted(spec.propositions)
        self.prop_index = {p: j for j, p in enumerate(self.props)}
        # ties go to the first (behavior, module name): renaming a module never changes
        # which behavior wins, and reordering the file changes nothing at all
        order = sorted(range(self.n), key=lambda i: (spec.modules[i].behavior, self.names[i]))
        self.name_rank = np.empty(self.n, dtype=np.int64)
        self.name_rank[order] = np.arange(self.n)
        m = len(self.props)

        def incidence(lists: list[tuple[str, ...]]) -> sp.csr_matrix:
            rows = [i for i, lst in enumerate(lists) for _ in lst]
            cols = [self.prop_index[j] for lst in lists for j in lst]
            return sp.csr_matrix((np.ones(len(rows)), (rows, cols)), shape=(self.n, m))

        self.C = incidence([mod.preconditions for mod in spec.modules])
        self.A = incidence([mod.add for mod in spec.modules])
        self.Dl = incidence([mod.delete for mod in spec.modules])
        self.n_pre = np.asarray(self.C.sum(axis=1)).ravel()  # #c_i
        self.n_add = np.asarray(self.A.sum(axis=1)).ravel()  # #a_i
        self.n_del = np.asarray(self.Dl.sum(axis=1)).ravel()  # #d_i
        self.n_M = np.asarray(self.C.sum(axis=0)).ravel()  # #M(j)
        self.n_A = np.asarray(self.A.sum(axis=0)).ravel()  # #A(j)
        self.n_U = np.asarray(self.Dl.sum(axis=0)).ravel()  # #U(j)
        self.goal_vec = np.zeros(m)
        for g, strength in spec.goals.items():
            self.goal_vec[self.prop_index[g]] = strength
        self.protected_vec = np.zeros(m)
        for r in spec.protected_goals:
            self.protected_vec[self.prop_index[r]] = 1.0
        self.links = {kind: self._link_arrays(kind) for kind in ("predecessor", "successor", "conflictor")}
        self.reset()

    def _link_arrays(self, kind: str) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        edges = self.spec.links.links(kind)
        src = np.array([self.index[u] for u, _, _ in edges], dtype=np.int64)
        dst = np.array([self.index[v] for _, v, _ in edges], dtype=np.int64)
        prop = np.array([self.prop_index[j] for _, _, j in edges], dtype=np.int64)
        return src, dst, prop

    def _pairs(self, kind: str, weight: np.ndarray) -> tuple[np.ndarray, np.ndarray, sp.csr_matrix]:
        """The distinct ``(source, target)`` pairs of one link kind, and a
        ``pairs × propositions`` matrix holding ``weight[edge]`` for every proposition
        that links the pair (several propositions may link the same two modules)."""
        src, dst, prop = self.links[kind]
        if len(src) == 0:
            empty = np.zeros(0, dtype=np.int64)
            return empty, empty, sp.csr_matrix((0, len(self.props)))
        key = src * self.n + dst
        uniq, pair_of_edge = np.unique(key, return_inverse=True)
        mat = sp.csr_matrix((weight, (pair_of_edge, prop)), shape=(len(uniq), len(self.props)))
        return uniq // self.n, uniq % self.n, mat

    # -- inputs --------------------------------------------------------------------
    def _state_vector(self, state: Collection[str]) -> np.ndarray:
        if isinstance(state, str):
            raise InputError(f"state must be a collection of propositions, not the string {state!r}")
        s = np.zeros(len(self.props))
        for p in state:
            j = self.prop_index.get(p)
            if j is not None:  # a proposition no module uses cannot change anything
                s[j] = 1.0
        return s

    def _bias_vector(self, bias: Mapping[str, float] | None) -> np.ndarray:
        beta = np.zeros(self.n)
        if not bias:
            return beta
        for name, value in bias.items():
            i = self.index.get(name)
            if i is None:
                raise UnknownNameError("module", str(name), self.names, key_path="bias")
            if isinstance(value, bool) or not isinstance(value, (int, float, np.floating, np.integer)) \
                    or not math.isfinite(value):
                # β is ξ or 0 in the paper (equation 4); a model may also ask for a negative
                # β (an effect with a negative weight), which maes clips at 0 like every activation
                raise InputError(f"bias of module '{name}' must be a finite number, got {value!r}",
                                 key_path="bias")
            beta[i] = float(value)
        return beta

    def _executable(self, s: np.ndarray) -> np.ndarray:
        # executable ⟺ every precondition true ⟺ (#true preconditions) == #c_i
        return (self.C @ s) >= self.n_pre - 0.5

    # -- the contract --------------------------------------------------------------
    def reset(self) -> None:
        self.activation = np.zeros(self.n)
        self.theta = float(self.spec.parameters.theta)
        self.tick = 0

    def _finish(self, arrays: dict[str, np.ndarray], executable: np.ndarray) -> TickRecord:
        """Select on ``arrays['activation']``, update θ and the carried activation."""
        alpha = arrays["activation"]
        theta = self.theta
        winner = select(alpha, executable, theta, self.name_rank)
        carried = alpha.copy()
        if winner is None:
            self.theta = THETA_DECAY * theta
        else:
            carried[winner] = 0.0
            self.theta = float(self.spec.parameters.theta)
        arrays["carried"] = carried
        self.activation = carried
        self.tick += 1
        return TickRecord(
            tick=self.tick,
            activation=dict(zip(self.names, alpha.tolist())),
            components=_LazyComponents(self.names, self.index, arrays),  # type: ignore[arg-type]
            executable=dict(zip(self.names, executable.tolist())),
            theta=theta,
            selected=None if winner is None else self.names[winner],
        )


class MaesNetwork(_SparseDynamics):
    """Maes 1989 as DESIGN §4 writes it, with β added after the decay.

    Per tick, from α(t−1): input from the state, the goals and the protected goals;
    backward spreading along predecessor links from non-executable modules, forward
    spreading along successor links from executable ones, activation taken away along
    conflictor links (only the stronger of two mutually conflicting modules inhibits);
    sum, clip at 0, rescale to mean π, add β, select. The carried activation is
    α = D + β (β stays in the activation the next tick spreads from), with the
    winner's reset to 0. A negative β (an effect with a negative weight) is clipped
    like every activation: α = max(D + β, 0), so it can hold a module at 0 for a tick
    but never makes it negative, and the next tick spreads from 0.
    """

    name: ClassVar[str] = "maes"

    def __init__(self, spec: BehaviorNetworkSpec) -> None:
        super().__init__(spec)
        p = spec.parameters
        # external inputs: constant matrices (state) and constant vectors (goals, protected)
        self.state_mat = (sp.diags(_inverse(self.n_pre)) @ self.C @ sp.diags(_inverse(self.n_M))).tocsr() * p.phi
        self.goal_input = p.gamma * _inverse(self.n_add) * (self.A @ (self.goal_vec * _inverse(self.n_A)))
        self.protected_input = p.delta * _inverse(self.n_del) * (self.Dl @ (self.protected_vec * _inverse(self.n_U)))
        # backward, x -> y along j: α_x · 1/#A(j) · 1/#a_y while j is false and x not executable
        src, dst, prop = self.links["predecessor"]
        self.bw = (src, prop, self._scatter(dst, _inverse(self.n_A)[prop] * _inverse(self.n_add)[dst]))
        # forward, x -> y along j: α_x · φ/γ · 1/#M(j) · 1/#c_y while j is false and x executable
        src, dst, prop = self.links["successor"]
        self.fw = (src, prop, self._scatter(dst, (p.phi / p.gamma) * _inverse(self.n_M)[prop] * _inverse(self.n_pre)[dst]))
        # conflictor, x takes from y: min(α_y, α_x · δ/γ · Σ_{j true} 1/#U(j) · 1/#d_y)
        src, dst, prop = self.links["conflictor"]
        weight = (p.delta / p.gamma) * _inverse(self.n_U)[prop] * _inverse(self.n_del)[dst]
        self.cf_src, self.cf_dst, self.cf_mat = self._pairs("conflictor", weight)
        pair_key = {(int(a), int(b)): k for k, (a, b) in enumerate(zip(self.cf_src, self.cf_dst))}
        self.cf_rev = np.array([pair_key.get((int(b), int(a)), -1) for a, b in zip(self.cf_src, self.cf_dst)],
                               dtype=np.int64)
        self.cf_scatter = self._scatter(self.cf_dst, np.ones(len(self.cf_dst)))
        self._small = self.n < _SMALL and len(self.props) < 64
        if self._small:
            self._build_small()

    def _build_small(self) -> None:
        """Python-float copies of the matrices, for :meth:`_step_small`."""

        def rows(m: sp.csr_matrix) -> tuple[tuple[tuple[int, float], ...], ...]:
            m = m.tocsr()
            return tuple(tuple(zip(m.indices[m.indptr[i]:m.indptr[i + 1]].tolist(),
                                   m.data[m.indptr[i]:m.indptr[i + 1]].tolist())) for i in range(m.shape[0]))

        self._sm_state = rows(self.state_mat)
        self._sm_C = rows(self.C)
        self._sm_pre = (self.n_pre - 0.5).tolist()
        self._sm_goal = self.goal_input.tolist()
        self._sm_protected = self.protected_input.tolist()
        self._sm_bw = (self.bw[0].tolist(), self.bw[1].tolist(), rows(self.bw[2]))
        self._sm_fw = (self.fw[0].tolist(), self.fw[1].tolist(), rows(self.fw[2]))
        # per target, its links' (source, proposition, weight) in the scatter row's order
        self._sm_bw_rows = tuple(tuple((self._sm_bw[0][k], self._sm_bw[1][k], wt) for k, wt in row)
                                 for row in self._sm_bw[2])
        self._sm_fw_rows = tuple(tuple((self._sm_fw[0][k], self._sm_fw[1][k], wt) for k, wt in row)
                                 for row in self._sm_fw[2])
        self._sm_cf = (self.cf_src.tolist(), self.cf_dst.tolist(), rows(self.cf_mat), self.cf_rev.tolist(),
                       rows(self.cf_scatter))
        self._sm_rank = self.name_rank.tolist()

    def _step_small(self, state: Collection[str], bias: Mapping[str, float] | None) -> TickRecord:
        """:meth:`step` on Python floats for a network of a few modules: the same
        operations in the same order as the sparse code (a CSR product sums each row in
        its stored order from 0; numpy sums fewer than eight values in order), so the
        same floats, without the fixed cost of a dozen numpy and scipy calls."""
        if isinstance(state, str):
            raise InputError(f"state must be a collection of propositions, not the string {state!r}")
        s = [0.0] * len(self.props)
        prop_index = self.prop_index
        for name in state:
            j = prop_index.get(name)
            if j is not None:  # a proposition no module uses cannot change anything
                s[j] = 1.0
        n = self.n
        if bias and any(v.__class__ is not float or not v >= 0.0 or v == math.inf for v in bias.values()):
            beta = self._bias_vector(bias).tolist()  # the checks and their errors
        elif bias:
            beta = [0.0] * n
            index = self.index
            for name, value in bias.items():
                i = index.get(name)
                if i is None:
                    raise UnknownNameError("module", str(name), self.names, key_path="bias")
                beta[i] = value
        else:
            beta = [0.0] * n
        false = [1.0 - v for v in s]
        p = self.spec.parameters
        matvec = _matvec

        executable = [c >= q for c, q in zip(matvec(self._sm_C, s), self._sm_pre)]
        prev = self.activation.tolist()
        state_in = matvec(self._sm_state, s)
        # spreading: each target's CSR row summed in stored order, the flow of link k
        # being prev[src_k] * (not) executable[src_k] * false[prop_k], as the sparse code
        backward = []
        for row in self._sm_bw_rows:
            acc = 0.0
            for a, j, wt in row:
                acc += wt * (prev[a] * (not executable[a]) * false[j])
            backward.append(acc)
        forward = []
        for row in self._sm_fw_rows:
            acc = 0.0
            for a, j, wt in row:
                acc += wt * (prev[a] * executable[a] * false[j])
            forward.append(acc)
        cf_src, cf_dst, cf_mat, cf_rev, cf_scatter = self._sm_cf
        if cf_src:
            w = matvec(cf_mat, s)
            amount = []
            for k, (a, b) in enumerate(zip(cf_src, cf_dst)):
                a_src, a_dst = prev[a], prev[b]
                v = min(a_dst, a_src * w[k])
                r = cf_rev[k]
                # of two modules inhibiting each other only the stronger one takes away; within
                # TIE_TOLERANCE they are equal and both take (float noise must not break the tie)
                if r >= 0 and w[r] > 0 and a_src < a_dst - TIE_TOLERANCE * max(1.0, a_dst):
                    v = 0.0
                amount.append(v)
            taken = matvec(cf_scatter, amount)
        else:
            taken = [0.0] * n
        goal, protected = self._sm_goal, self._sm_protected
        total, clipped = [], []
        mass = 0.0
        for i in range(n):
            v = prev[i] + state_in[i] + goal[i] - protected[i] + backward[i] + forward[i] - taken[i]
            total.append(v)
            v = 0.0 if v < 0.0 else v  # np.maximum(v, 0.0), NaN and signed zero included
            clipped.append(v)
            mass += v
        if mass > 0:
            target = n * p.pi
            decayed = [v / mass * target for v in clipped]  # divide first: no overflow for a tiny mass
            factor = min(target / mass, sys.float_info.max)
        else:
            decayed, factor = clipped, 1.0
        # a negative β can hold a module down to 0, never below (Maes's activations are >= 0)
        alpha = [d + b if d + b > 0.0 else 0.0 for d, b in zip(decayed, beta)]
        # selection (see select()): the highest qualifying activation, ties to the first name
        theta = self.theta
        winner = None
        reach = theta_floor(theta)
        qualifying = [i for i in range(n) if executable[i] and alpha[i] >= reach]
        if qualifying:
            best = max(alpha[i] for i in qualifying)
            floor = best - TIE_TOLERANCE * max(1.0, abs(best))
            winner = min((i for i in qualifying if alpha[i] >= floor), key=self._sm_rank.__getitem__)
        carried = list(alpha)
        if winner is None:
            self.theta = THETA_DECAY * theta
        else:
            carried[winner] = 0.0
            self.theta = float(p.theta)
        arrays = {
            "previous": prev, "state": state_in, "goals": goal, "protected": protected,
            "backward": backward, "forward": forward, "conflictor": taken, "sum": total,
            "clipped": clipped, "decay_factor": [factor] * n, "decayed": decayed, "bias": beta,
            "activation": alpha, "carried": carried,
        }
        self.activation = np.array(carried)
        self.tick += 1
        return TickRecord(
            tick=self.tick,
            activation=dict(zip(self.names, alpha)),
            components=_LazyComponents(self.names, self.index, arrays),  # type: ignore[arg-type]
            executable=dict(zip(self.names, executable)),
            theta=theta,
            selected=None if winner is None else self.names[winner],
        )

    def _scatter(self, dst: np.ndarray, weight: np.ndarray) -> sp.csr_matrix:
        """``modules × links`` matrix summing weighted link flows into their targets."""
        return sp.csr_matrix((weight, (dst, np.arange(len(dst)))), shape=(self.n, len(dst)))

    def step(self, state: Collection[str], bias: Mapping[str, float] | None = None) -> TickRecord:
        if self._small:
            return self._step_small(state, bias)
        s = self._state_vector(state)
        beta = self._bias_vector(bias)
        false = 1.0 - s
        executable = self._executable(s)
        prev = self.activation
        p = self.spec.parameters

        state_in = self.state_mat @ s
        src, prop, scatter = self.bw
        backward = scatter @ (prev[src] * ~executable[src] * false[prop])
        src, prop, scatter = self.fw
        forward = scatter @ (prev[src] * executable[src] * false[prop])
        if len(self.cf_src):
            w = self.cf_mat @ s
            a_src, a_dst = prev[self.cf_src], prev[self.cf_dst]
            amount = np.minimum(a_dst, a_src * w)
            mutual = np.zeros(len(w), dtype=bool)
            has_rev = self.cf_rev >= 0
            mutual[has_rev] = w[self.cf_rev[has_rev]] > 0
            # of two modules inhibiting each other only the stronger one takes away; within
            # TIE_TOLERANCE they are equal and both take (float noise must not break the tie)
            amount[mutual & (a_src < a_dst - TIE_TOLERANCE * np.maximum(1.0, a_dst))] = 0.0
            taken = self.cf_scatter @ amount
        else:
            taken = np.zeros(self.n)

        total = prev + state_in + self.goal_input - self.protected_input + backward + forward - taken
        clipped = np.maximum(total, 0.0)
        mass = float(clipped.sum())
        if mass > 0:
            target = self.n * p.pi
            decayed = clipped / mass * target  # divide first: no overflow for a tiny mass
            factor = min(target / mass, sys.float_info.max)
        else:
            decayed, factor = clipped, 1.0
        alpha = np.maximum(decayed + beta, 0.0)  # a negative β stops at 0, as in the small path
        arrays = {
            "previous": prev, "state": state_in, "goals": self.goal_input,
            "protected": self.protected_input, "backward": backward, "forward": forward,
            "conflictor": taken, "sum": total, "clipped": clipped,
            "decay_factor": np.full(self.n, factor), "decayed": decayed, "bias": beta,
            "activation": alpha,
        }
        return self._finish(arrays, executable)


class MinChoNetwork(_SparseDynamics):
    """The paper's equations 1–5 read literally.

    α(b_i, t) = D(b_i, t) + β(b_i, t), with D (equation 3) recomputed each tick from
    indicators — nothing carries over from the previous tick except θ:

    - S = φ · #(true preconditions), G = γ · Σ strengths of goals in the add list,
      P = δ · #(protected goals in the delete list);
    - SP_EW: γ per module x ≠ i with a predecessor link x → i active (a false
      proposition in x's preconditions and i's add list);
    - SP_FW: φ per executable module x ≠ i with a successor link x → i active (a false
      proposition in x's add list and i's preconditions);
    - SP_PG: δ per module x ≠ i with a conflictor link x → i active (a true proposition
      in x's preconditions and i's delete list) — taken away from i.

    Each SP term is 1 per linked pair, however many propositions link the pair. There
    is no clipping and no decay; selection is equation 1 with equation 5's θ rule.
    """

    name: ClassVar[str] = "min-cho"

    def __init__(self, spec: BehaviorNetworkSpec) -> None:
        super().__init__(spec)
        self.pairs = {}
        for kind in ("predecessor", "successor", "conflictor"):
            n_edges = len(self.links[kind][0])
            src, dst, mat = self._pairs(kind, np.ones(n_edges))
            scatter = sp.csr_matrix((np.ones(len(dst)), (dst, np.arange(len(dst)))), shape=(self.n, len(dst)))
            self.pairs[kind] = (src, mat, scatter)

    def step(self, state: Collection[str], bias: Mapping[str, float] | None = None) -> TickRecord:
        s = self._state_vector(state)
        beta = self._bias_vector(bias)
        false = 1.0 - s
        executable = self._executable(s)
        p = self.spec.parameters

        state_in = p.phi * (self.C @ s)
        goals = p.gamma * (self.A @ self.goal_vec)
        protected = p.delta * (self.Dl @ self.protected_vec)
        src, mat, scatter = self.pairs["predecessor"]
        backward = p.gamma * (scatter @ ((mat @ false) > 0).astype(float))
        src, mat, scatter = self.pairs["successor"]
        forward = p.phi * (scatter @ (((mat @ false) > 0) & executable[src]).astype(float))
        src, mat, scatter = self.pairs["conflictor"]
        taken = p.delta * (scatter @ ((mat @ s) > 0).astype(float))
        total = state_in + goals - protected + backward + forward - taken
        alpha = total + beta
        zeros = np.zeros(self.n)
        arrays = {
            "previous": zeros, "state": state_in, "goals": goals, "protected": protected,
            "backward": backward, "forward": forward, "conflictor": taken, "sum": total,
            "clipped": total, "decay_factor": np.ones(self.n), "decayed": total, "bias": beta,
            "activation": alpha,
        }
        return self._finish(arrays, executable)
