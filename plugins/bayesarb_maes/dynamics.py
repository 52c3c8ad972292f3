"""Vectorized behavior-network dynamics.

Both dynamics turn the network's :class:`~bayesarb.behaviornet.LinkGraph` and its
module lists into index arrays once, when the network is built: one entry per (module,
proposition) a list names and one per link, each with its constant weight. A tick is
then a handful of gathers and ``numpy.bincount`` sums over those arrays, whatever the
network's size: linear in the number of entries and links, and only a few dozen numpy
calls for a network of four modules.

``maes`` (:class:`MaesNetwork`) follows DESIGN §4 term by term. ``min-cho``
(:class:`MinChoNetwork`) reads the paper's equations 1–5 literally. Every
interpretation is listed in ``docs/behavior-network.md``; the ones a reader of the code
needs are repeated where they are made.
"""

from __future__ import annotations

import math
import sys
from collections.abc import Collection, Iterator, Mapping, Sequence
from dataclasses import dataclass
from typing import ClassVar

import numpy as np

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

_COMPONENT_KEYS = (
    "previous", "state", "goals", "protected", "backward", "forward", "conflictor",
    "sum", "clipped", "decay_factor", "decayed", "bias", "activation", "carried",
)


def select(activation: Sequence[float], executable: Sequence[bool], theta: float,
           name_rank: Sequence[int]) -> int | None:
    """Index of the selected module, or ``None``: among executable modules with
    ``α ≥ θ`` the highest; ties (within :data:`TIE_TOLERANCE`) go to the first name.
    ``α ≥ θ`` holds within the same tolerance: float sums in another order must not
    decide whether a module reaches θ. (Python floats: one pass over the modules.)"""
    reach = theta_floor(theta)
    qualifying = [i for i, (a, e) in enumerate(zip(activation, executable)) if e and a >= reach]
    if not qualifying:
        return None
    best = max(activation[i] for i in qualifying)
    floor = best - TIE_TOLERANCE * max(1.0, abs(best))
    return min((i for i in qualifying if activation[i] >= floor), key=name_rank.__getitem__)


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


@dataclass(frozen=True)
class _Entries:
    """One module list kind (preconditions, add or delete lists) as index arrays: entry
    ``k`` says module ``module[k]`` lists proposition ``prop[k]``."""

    module: np.ndarray
    prop: np.ndarray
    per_module: np.ndarray   # how many propositions each module lists (#c_i, #a_i, #d_i)
    per_prop: np.ndarray     # how many modules list each proposition (#M(j), #A(j), #U(j))

    @classmethod
    def of(cls, lists: Sequence[Sequence[str]], prop_index: Mapping[str, int], n_props: int) -> "_Entries":
        module = np.array([i for i, lst in enumerate(lists) for _ in lst], dtype=np.int64)
        prop = np.array([prop_index[j] for lst in lists for j in lst], dtype=np.int64)
        return cls(module, prop, np.bincount(module, minlength=len(lists)).astype(float),
                   np.bincount(prop, minlength=n_props).astype(float))

    def sum(self, per_entry: np.ndarray, n_modules: int) -> np.ndarray:
        """Per module, the sum of ``per_entry`` over its entries."""
        return np.bincount(self.module, weights=per_entry, minlength=n_modules)


@dataclass(frozen=True)
class _Links:
    """One link kind: link ``k`` goes from ``src[k]`` to ``dst[k]`` through ``prop[k]``."""

    src: np.ndarray
    dst: np.ndarray
    prop: np.ndarray


@dataclass(frozen=True)
class _Pairs:
    """The distinct (source, target) module pairs of one link kind: several propositions
    may link the same two modules; ``pair_of_link[k]`` is link ``k``'s pair."""

    src: np.ndarray
    dst: np.ndarray
    pair_of_link: np.ndarray

    def __len__(self) -> int:
        return len(self.src)

    def sum(self, per_link: np.ndarray) -> np.ndarray:
        """Per pair, the sum of ``per_link`` over its links."""
        return np.bincount(self.pair_of_link, weights=per_link, minlength=len(self.src))


@dataclass(frozen=True)
class _StateTerms:
    """The parts of a ``maes`` tick that depend on the state alone."""

    executable: np.ndarray
    state_in: np.ndarray          # input from the state
    inputs: np.ndarray            # state + goals - protected goals
    spread_weight: np.ndarray     # per spreading link: its weight while it carries, else 0
    conflict_strength: np.ndarray  # per conflictor pair: Σ over its true propositions of δ/γ/#U(j)/#d_y
    mutual: np.ndarray            # per conflictor pair: the reverse pair is active too


#: distinct states whose terms a ``maes`` network keeps (then it starts again): a robot's
#: perception yields a few dozen; a random test network may yield a new one every tick
_STATES_KEPT = 4096


class _NetworkArrays(BehaviorNetwork):
    """Shared set-up (module lists and links as index arrays), input checks and selection."""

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
        rank = [0] * self.n
        for position, i in enumerate(order):
            rank[i] = position
        self.name_rank = rank
        m = len(self.props)
        self.preconditions = _Entries.of([mod.preconditions for mod in spec.modules], self.prop_index, m)
        self.adds = _Entries.of([mod.add for mod in spec.modules], self.prop_index, m)
        self.deletes = _Entries.of([mod.delete for mod in spec.modules], self.prop_index, m)
        self.goal_strength = np.zeros(m)
        for g, strength in spec.goals.items():
            self.goal_strength[self.prop_index[g]] = strength
        self.is_protected = np.zeros(m)
        for r in spec.protected_goals:
            self.is_protected[self.prop_index[r]] = 1.0
        self.links = {kind: self._links(kind) for kind in ("predecessor", "successor", "conflictor")}
        self.reset()

    def _links(self, kind: str) -> _Links:
        edges = self.spec.links.links(kind)
        return _Links(np.array([self.index[u] for u, _, _ in edges], dtype=np.int64),
                      np.array([self.index[v] for _, v, _ in edges], dtype=np.int64),
                      np.array([self.prop_index[j] for _, _, j in edges], dtype=np.int64))

    def _pairs(self, kind: str) -> _Pairs:
        links = self.links[kind]
        key = links.src * self.n + links.dst
        uniq, pair_of_link = np.unique(key, return_inverse=True)
        return _Pairs(uniq // self.n, uniq % self.n, pair_of_link.reshape(-1))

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
        index = self.index
        for name, value in bias.items():
            i = index.get(name)
            if i is None:
                raise UnknownNameError("module", str(name), self.names, key_path="bias")
            # a Python float (what compute_bias gives, every module every tick) needs only
            # the finiteness check; anything else is checked for its type first
            if (value.__class__ is not float and (isinstance(value, bool) or not isinstance(
                    value, (int, float, np.floating, np.integer)))) or not math.isfinite(value):
                # β is ξ or 0 in the paper (equation 4); a model may also ask for a negative
                # β (an effect with a negative weight), which maes clips at 0 like every activation
                raise InputError(f"bias of module '{name}' must be a finite number, got {value!r}",
                                 key_path="bias")
            beta[i] = float(value)
        return beta

    def _executable(self, s: np.ndarray) -> np.ndarray:
        # executable ⟺ every precondition true ⟺ (#true preconditions) == #c_i
        pre = self.preconditions
        return pre.sum(s[pre.prop], self.n) >= pre.per_module - 0.5

    # -- the contract --------------------------------------------------------------
    def reset(self) -> None:
        self.activation = np.zeros(self.n)
        self.theta = float(self.spec.parameters.theta)
        self.tick = 0

    def _finish(self, arrays: dict[str, np.ndarray], executable: np.ndarray) -> TickRecord:
        """Select on ``arrays['activation']``, update θ and the carried activation."""
        alpha = arrays["activation"]
        alpha_values, executable_flags = alpha.tolist(), executable.tolist()
        theta = self.theta
        winner = select(alpha_values, executable_flags, theta, self.name_rank)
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
            activation=dict(zip(self.names, alpha_values)),
            components=_LazyComponents(self.names, self.index, arrays),  # type: ignore[arg-type]
            executable=dict(zip(self.names, executable_flags)),
            theta=theta,
            selected=None if winner is None else self.names[winner],
        )


class MaesNetwork(_NetworkArrays):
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
        pre, adds, deletes = self.preconditions, self.adds, self.deletes
        # state input per precondition entry (i, j) while j is true: φ · 1/#M(j) · 1/#c_i
        self.state_weight = p.phi * _inverse(pre.per_prop)[pre.prop] * _inverse(pre.per_module)[pre.module]
        # constant inputs: γ · Σ_{goals j in a_i} strength_j / #A(j) / #a_i, and δ likewise for
        # the protected goals in d_i
        self.goal_input = p.gamma * _inverse(adds.per_module) * adds.sum(
            (self.goal_strength * _inverse(adds.per_prop))[adds.prop], self.n)
        self.protected_input = p.delta * _inverse(deletes.per_module) * deletes.sum(
            (self.is_protected * _inverse(deletes.per_prop))[deletes.prop], self.n)
        # spreading, x -> y along a false j; backward (predecessor links, x not executable):
        # α_x · 1/#A(j) · 1/#a_y; forward (successor links, x executable): α_x · φ/γ · 1/#M(j) · 1/#c_y.
        # Both kinds in one set of arrays: the target index of a forward link is offset by
        # n, so one bincount gives both sums.
        back, fore = self.links["predecessor"], self.links["successor"]
        self.spread_src = np.concatenate([back.src, fore.src])
        self.spread_prop = np.concatenate([back.prop, fore.prop])
        self.spread_target = np.concatenate([back.dst, fore.dst + self.n])
        self.spread_from_executable = np.concatenate([np.zeros(len(back.src), bool), np.ones(len(fore.src), bool)])
        self.spread_weight = np.concatenate([
            _inverse(adds.per_prop)[back.prop] * _inverse(adds.per_module)[back.dst],
            (p.phi / p.gamma) * _inverse(pre.per_prop)[fore.prop] * _inverse(pre.per_module)[fore.dst],
        ])
        # conflictor, x takes from y: min(α_y, α_x · Σ_{j true} δ/γ · 1/#U(j) · 1/#d_y)
        cf = self.links["conflictor"]
        self.conflict_weight = (p.delta / p.gamma) * _inverse(deletes.per_prop)[cf.prop] \
            * _inverse(deletes.per_module)[cf.dst]
        self.conflict_pairs = self._pairs("conflictor")
        pair_key = {(int(a), int(b)): k for k, (a, b) in enumerate(zip(self.conflict_pairs.src,
                                                                      self.conflict_pairs.dst))}
        #: per conflictor pair (x, y), the index of the pair (y, x), or -1
        self.reverse_pair = np.array([pair_key.get((int(b), int(a)), -1)
                                      for a, b in zip(self.conflict_pairs.src, self.conflict_pairs.dst)],
                                     dtype=np.int64)
        self.has_reverse = self.reverse_pair >= 0
        self._by_state: dict[frozenset[str], _StateTerms] = {}

    def _state_terms(self, state: Collection[str]) -> _StateTerms:
        """What a tick takes from the state alone, worked out once per distinct state
        (a robot's perception yields few): it is the same every time that state recurs."""
        key = state if isinstance(state, frozenset) else None
        terms = self._by_state.get(key) if key is not None else None
        if terms is not None:
            return terms
        s = self._state_vector(state)
        false = 1.0 - s
        executable = self._executable(s)
        pre = self.preconditions
        state_in = pre.sum(self.state_weight * s[pre.prop], self.n)
        # a link carries activation while its proposition is false and its source is (for
        # forward spreading) or is not (backward) executable
        flowing = executable[self.spread_src] == self.spread_from_executable
        cf = self.links["conflictor"]
        strength = self.conflict_pairs.sum(self.conflict_weight * s[cf.prop])
        terms = _StateTerms(
            executable=executable,
            state_in=state_in,
            inputs=state_in + self.goal_input - self.protected_input,
            spread_weight=self.spread_weight * flowing * false[self.spread_prop],
            conflict_strength=strength,
            mutual=self.has_reverse & (strength[self.reverse_pair] > 0),
        )
        if key is not None:
            if len(self._by_state) >= _STATES_KEPT:
                self._by_state.clear()
            self._by_state[key] = terms
        return terms

    def step(self, state: Collection[str], bias: Mapping[str, float] | None = None) -> TickRecord:
        terms = self._state_terms(state)
        beta = self._bias_vector(bias)
        prev = self.activation
        n = self.n

        spread = np.bincount(self.spread_target, weights=terms.spread_weight * prev[self.spread_src], minlength=2 * n)
        backward, forward = spread[:n], spread[n:]
        pairs = self.conflict_pairs
        if len(pairs):
            a_src, a_dst = prev[pairs.src], prev[pairs.dst]
            amount = np.minimum(a_dst, a_src * terms.conflict_strength)
            # of two modules inhibiting each other only the stronger one takes away; within
            # TIE_TOLERANCE they are equal and both take (float noise must not break the tie)
            amount[terms.mutual & (a_src < a_dst - TIE_TOLERANCE * np.maximum(1.0, a_dst))] = 0.0
            taken: np.ndarray = np.bincount(pairs.dst, weights=amount, minlength=n)
        else:
            taken = np.zeros(n)

        total = prev + terms.inputs + backward + forward - taken
        clipped = np.maximum(total, 0.0)
        mass = float(clipped.sum())
        if mass > 0:
            target = n * self.spec.parameters.pi
            decayed = clipped / mass * target  # divide first: no overflow for a tiny mass
            factor = min(target / mass, sys.float_info.max)
        else:
            decayed, factor = clipped, 1.0
        alpha = np.maximum(decayed + beta, 0.0)  # a negative β holds a module down to 0, never below
        arrays = {
            "previous": prev, "state": terms.state_in, "goals": self.goal_input,
            "protected": self.protected_input, "backward": backward, "forward": forward,
            "conflictor": taken, "sum": total, "clipped": clipped,
            "decay_factor": np.full(n, factor), "decayed": decayed, "bias": beta,
            "activation": alpha,
        }
        return self._finish(arrays, terms.executable)


class MinChoNetwork(_NetworkArrays):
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
        self.pairs = {kind: self._pairs(kind) for kind in ("predecessor", "successor", "conflictor")}

    def _active_pairs(self, kind: str, truth: np.ndarray) -> np.ndarray:
        """Per linked pair of ``kind``, whether some linking proposition has ``truth`` 1."""
        return self.pairs[kind].sum(truth[self.links[kind].prop]) > 0

    def step(self, state: Collection[str], bias: Mapping[str, float] | None = None) -> TickRecord:
        s = self._state_vector(state)
        beta = self._bias_vector(bias)
        false = 1.0 - s
        executable = self._executable(s)
        p = self.spec.parameters
        n = self.n

        pre, adds, deletes = self.preconditions, self.adds, self.deletes
        state_in = p.phi * pre.sum(s[pre.prop], n)
        goals = p.gamma * adds.sum(self.goal_strength[adds.prop], n)
        protected = p.delta * deletes.sum(self.is_protected[deletes.prop], n)
        back, fore, conflict = self.pairs["predecessor"], self.pairs["successor"], self.pairs["conflictor"]
        backward = p.gamma * np.bincount(back.dst, weights=self._active_pairs("predecessor", false), minlength=n)
        forward = p.phi * np.bincount(fore.dst, weights=self._active_pairs("successor", false) & executable[fore.src],
                                      minlength=n)
        taken = p.delta * np.bincount(conflict.dst, weights=self._active_pairs("conflictor", s), minlength=n)
        total = state_in + goals - protected + backward + forward - taken
        alpha = total + beta
        zeros = np.zeros(n)
        arrays = {
            "previous": zeros, "state": state_in, "goals": goals, "protected": protected,
            "backward": backward, "forward": forward, "conflictor": taken, "sum": total,
            "clipped": total, "decay_factor": np.ones(n), "decayed": total, "bias": beta,
            "activation": alpha,
        }
        return self._finish(arrays, executable)
