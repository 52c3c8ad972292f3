"""Plain-Python loop implementations of both dynamics, written straight from the
formulas of DESIGN §4 (``maes``) and the paper's equations 1–5 (``min-cho``).

They share no code with the vectorized plugins (not even the link graph), so tests use
them as an independent truth and the benchmark as the baseline of its speed-up ratio.
They are slow on purpose: one Python loop per sum of the formulas.
"""

from __future__ import annotations

from collections.abc import Collection, Mapping

from bayesarb.behaviornet import BehaviorNetworkSpec

__all__ = ["ReferenceMaes", "ReferenceMinCho"]

_TIE = 1e-9


def _select(names: list[str], alpha: dict[str, float], executable: dict[str, bool], theta: float,
            behavior: dict[str, str]) -> str | None:
    qualifying = [m for m in names if executable[m] and alpha[m] >= theta - _TIE * max(1.0, abs(theta))]
    if not qualifying:
        return None
    best = max(alpha[m] for m in qualifying)
    tied = [m for m in qualifying if alpha[m] >= best - _TIE * max(1.0, abs(best))]
    return min(tied, key=lambda m: (behavior[m], m))


class _Reference:
    def __init__(self, spec: BehaviorNetworkSpec) -> None:
        self.spec = spec
        self.mods = {m.name: m for m in spec.modules}
        self.names = [m.name for m in spec.modules]
        self.reset()

    def reset(self) -> None:
        self.alpha = {m: 0.0 for m in self.names}
        self.theta = self.spec.parameters.theta
        self.tick = 0

    def _count(self, prop: str, which: str) -> int:
        return sum(1 for m in self.spec.modules if prop in getattr(m, which))

    def _select_and_update(self, alpha: dict[str, float], executable: dict[str, bool]) -> dict:
        theta = self.theta
        winner = _select(self.names, alpha, executable, theta, {m: self.mods[m].behavior for m in self.names})
        carried = dict(alpha)
        if winner is None:
            self.theta = 0.9 * theta
        else:
            carried[winner] = 0.0
            self.theta = self.spec.parameters.theta
        self.alpha = carried
        self.tick += 1
        return {"tick": self.tick, "activation": alpha, "theta": theta, "selected": winner,
                "executable": executable}


class ReferenceMaes(_Reference):
    """DESIGN §4, one loop per sum; returns a plain dict per tick."""

    def step(self, state: Collection[str], bias: Mapping[str, float] | None = None) -> dict:
        p = self.spec.parameters
        S = set(state)
        bias = dict(bias or {})
        prev = self.alpha
        ex = {m: all(j in S for j in self.mods[m].preconditions) for m in self.names}
        comp: dict[str, dict[str, float]] = {}
        for i in self.names:
            mi = self.mods[i]
            st = 0.0
            for j in mi.preconditions:
                if j in S:
                    st += p.phi / self._count(j, "preconditions") / len(mi.preconditions)
            go = 0.0
            for j in mi.add:
                if j in self.spec.goals:
                    go += p.gamma * self.spec.goals[j] / self._count(j, "add") / len(mi.add)
            pr = 0.0
            for j in mi.delete:
                if j in self.spec.protected_goals:
                    pr += p.delta / self._count(j, "delete") / len(mi.delete)
            bw = fw = cf = 0.0
            for x in self.names:
                if x == i:
                    continue
                mx = self.mods[x]
                if not ex[x]:
                    for j in mx.preconditions:
                        if j in mi.add and j not in S:
                            bw += prev[x] / self._count(j, "add") / len(mi.add)
                if ex[x]:
                    for j in mx.add:
                        if j in mi.preconditions and j not in S:
                            fw += prev[x] * (p.phi / p.gamma) / self._count(j, "preconditions") / len(mi.preconditions)
                # x takes away from i
                w = 0.0
                for j in mx.preconditions:
                    if j in mi.delete and j in S:
                        w += 1.0 / self._count(j, "delete") / len(mi.delete)
                if w > 0:
                    i_conflicts_x = any(j in mx.delete and j in S for j in mi.preconditions)
                    # equal within _TIE (as in selection): both take
                    weaker = prev[x] < prev[i] - _TIE * max(1.0, abs(prev[i]))
                    if not (i_conflicts_x and weaker):
                        cf += min(prev[i], prev[x] * (p.delta / p.gamma) * w)
            total = prev[i] + st + go - pr + bw + fw - cf
            comp[i] = {"state": st, "goals": go, "protected": pr, "backward": bw, "forward": fw,
                       "conflictor": cf, "sum": total, "clipped": max(total, 0.0)}
        mass = sum(c["clipped"] for c in comp.values())
        n = len(self.names)
        alpha = {}
        for i in self.names:
            c = comp[i]
            c["decayed"] = c["clipped"] / mass * n * p.pi if mass > 0 else c["clipped"]
            c["bias"] = float(bias.get(i, 0.0))
            alpha[i] = max(c["decayed"] + c["bias"], 0.0)  # a negative β stops at 0
        out = self._select_and_update(alpha, ex)
        out["components"] = comp
        return out


class ReferenceMinCho(_Reference):
    """The paper's equations 1–5 with indicator links, one loop per sum."""

    def step(self, state: Collection[str], bias: Mapping[str, float] | None = None) -> dict:
        p = self.spec.parameters
        S = set(state)
        bias = dict(bias or {})
        ex = {m: all(j in S for j in self.mods[m].preconditions) for m in self.names}
        alpha = {}
        for i in self.names:
            mi = self.mods[i]
            d = p.phi * sum(1 for j in mi.preconditions if j in S)
            d += p.gamma * sum(self.spec.goals[j] for j in mi.add if j in self.spec.goals)
            d -= p.delta * sum(1 for j in mi.delete if j in self.spec.protected_goals)
            for x in self.names:
                if x == i:
                    continue
                mx = self.mods[x]
                if any(j in mi.add and j not in S for j in mx.preconditions):
                    d += p.gamma
                if ex[x] and any(j in mi.preconditions and j not in S for j in mx.add):
                    d += p.phi
                if any(j in mi.delete and j in S for j in mx.preconditions):
                    d -= p.delta
            alpha[i] = d + float(bias.get(i, 0.0))
        return self._select_and_update(alpha, ex)
