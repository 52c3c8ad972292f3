"""Checking a scenario's ``expect:`` block against results.

Used by ``bayesarb run`` (the single-run expectations) and by the pytest plugin
(all of them, including success rates over many seeded trials).
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from typing import Any

from .errors import ScenarioError
from .scenario import ExpectSpec, Scenario

__all__ = ["single_run_failures", "trial_failures", "ExpectBatch", "plan_batches", "check_expect", "RATE_KEYS"]

#: expectations that only make sense over many seeded trials
RATE_KEYS = ("min_success_rate", "min_margin")


def single_run_failures(scenario: Scenario, summary: Mapping[str, Any]) -> list[str]:
    """What a single run's summary fails of the scenario's expectations (``[]`` = none).

    Only checked when the expectations apply to the run: the same arm, and (when the
    block lists ``seeds``) a seed among them.
    """
    e = scenario.expect
    if e is None or summary.get("arm", "proposed") != e.arm:
        return []
    if e.seeds is not None and summary.get("seed") not in e.seeds:
        return []
    out: list[str] = []
    if e.outcome is not None and summary["outcome"] != e.outcome:
        out.append(f"outcome {summary['outcome']!r}, expected {e.outcome!r}")
    if e.max_time_to_goal_s is not None:
        if summary["outcome"] != "success":
            # a deadline on reaching the goal is missed when the goal is never reached
            if e.outcome is None or e.outcome == "success":
                out.append(f"goal not reached ({summary['outcome']} after {summary['time_s']:.1f} s), "
                           f"expected within {e.max_time_to_goal_s} s")
        elif summary["time_s"] > e.max_time_to_goal_s:
            out.append(f"time to goal {summary['time_s']:.1f} s, expected at most {e.max_time_to_goal_s} s")
    if e.max_collisions is not None and e.max_collisions == 0 and summary["outcome"] == "collision":
        out.append(f"a collision (with {summary.get('collided_with')}), expected none")
    seen = summary.get("behaviors", {})
    for b in e.behaviors_present:
        if not seen.get(b):
            out.append(f"behavior {b!r} never ran, expected it to")
    for b in e.behaviors_absent:
        if seen.get(b):
            out.append(f"behavior {b!r} ran {seen[b]} ticks, expected it never to")
    return out


@dataclass(frozen=True)
class ExpectBatch:
    """One unit of checking: the seeds to run, the arms to run them on, and whether the
    expectations are checked per run (``kind="single"``) or over the batch (``"trials"``)."""

    kind: str
    seeds: tuple[int, ...]
    arms: tuple[str, ...]
    base_seed: int | None = None  # set when the seeds derive from it (``trials: N``)

    @property
    def label(self) -> str:
        if self.kind == "single":
            return f"seed={self.seeds[0]}"
        if self.base_seed is not None:
            return f"{'+'.join(self.arms)},trials={len(self.seeds)},base_seed={self.base_seed}"
        lo, hi = self.seeds[0], self.seeds[-1]
        contiguous = list(self.seeds) == list(range(lo, hi + 1))
        span = f"{lo}-{hi}" if contiguous else ",".join(map(str, self.seeds))
        return f"{'+'.join(self.arms)},trials={len(self.seeds)},seeds={span}"


def _has_rate_checks(e: ExpectSpec) -> bool:
    return any(getattr(e, k) is not None for k in RATE_KEYS)


def plan_batches(scenario: Scenario) -> list[ExpectBatch]:
    """How the pytest plugin splits a scenario's ``expect:`` block into test items.

    - ``trials: N`` → one batch of N trials from the base seed ``expect.seed`` (default:
      the scenario's ``seed``), the very trials ``bayesarb compare --trials N --seed S``
      runs; every expectation is checked over the batch.
    - rate expectations (``min_success_rate``, ``min_margin``) with ``seeds`` and no
      ``trials`` → one batch of those seeds.
    - otherwise → one single-run item per seed in ``seeds`` (default: ``[seed]``).

    ``min_margin`` runs ``margin_over`` and ``arm`` on the same seeds. Raises
    :class:`~bayesarb.errors.ScenarioError` (a :class:`ValueError`) with the key path for a
    rate expectation without ``trials`` or ``seeds``, and for an arm no plugin registers
    and the scenario does not define (with "did you mean").
    """
    e = scenario.expect
    if e is None:
        return []
    first = scenario.seed if e.seed is None else e.seed
    arms: tuple[str, ...] = (e.margin_over, e.arm) if e.min_margin is not None else (e.arm,)
    from .arms import arm_names  # the registry of arms needs the plugin host
    from .errors import did_you_mean

    known = arm_names(scenario)
    for key, name in (("arm", e.arm), ("margin_over", e.margin_over if e.min_margin is not None else None)):
        if name is not None and name not in known:
            raise ScenarioError(f"unknown arm '{name}'{did_you_mean(name, known)}; known: {', '.join(known)}",
                                key_path=["expect", key])
    if len(set(arms)) != len(arms):
        raise ScenarioError(f"expect.arm and expect.margin_over are the same arm '{e.arm}'",
                            key_path="expect.min_margin")
    if e.trials is not None:
        from .experiment import trial_seeds  # the seeds `bayesarb compare --trials N --seed S` uses

        return [ExpectBatch("trials", tuple(trial_seeds(first, e.trials)), arms, first)]
    if _has_rate_checks(e):
        if not e.seeds:
            raise ScenarioError("expect.min_success_rate / expect.min_margin need expect.trials (or a list in "
                                "expect.seeds)", key_path="expect")
        return [ExpectBatch("trials", tuple(e.seeds), arms)]
    seeds = e.seeds if e.seeds else [first]
    return [ExpectBatch("single", (int(s),), (e.arm,)) for s in seeds]


def check_expect(scenario: Scenario) -> None:
    """Refuse, as bad input naming the scenario file, an ``expect:`` block whose items
    could not be planned (:func:`plan_batches`): an unknown arm would otherwise make
    ``bayesarb run`` skip the expectations and ``bayesarb validate`` pass."""
    try:
        plan_batches(scenario)
    except ScenarioError as exc:
        raise ScenarioError(exc.problem, file=scenario.source, key_path=exc.key_path) from None


def _rate(summaries: Sequence[Mapping[str, Any]], outcome: str) -> float:
    return sum(1 for s in summaries if s["outcome"] == outcome) / len(summaries) if summaries else 0.0


def trial_failures(expect: ExpectSpec, summaries: Mapping[str, Sequence[Mapping[str, Any]]]) -> list[str]:
    """What a batch of seeded trials fails of ``expect`` (``[]`` = none).

    ``summaries[arm]`` lists one run summary per seed (as ``bayesarb run --json``
    prints). Over the batch of the expected arm:

    - ``min_success_rate``: the fraction of successes is at least this;
    - ``min_margin``: the arm's success rate minus ``margin_over``'s (default the
      baseline) is at least this;
    - ``max_collisions``: at most this many trials ended in a collision;
    - ``max_time_to_goal_s``: every trial that reached the goal did so within this;
    - ``outcome``: every trial ended so;
    - ``behaviors_present`` / ``behaviors_absent``: the behavior ran in at least one
      trial / in none.
    """
    e = expect
    out: list[str] = []
    runs = list(summaries.get(e.arm, []))
    n = len(runs)
    if e.min_success_rate is not None:
        rate = _rate(runs, "success")
        if rate < e.min_success_rate - 1e-12:
            k = sum(1 for s in runs if s["outcome"] == "success")
            out.append(f"{e.arm} success rate {rate:.3f} ({k}/{n}), expected at least {e.min_success_rate}")
    if e.min_margin is not None:
        other = e.margin_over
        base, prop = list(summaries.get(other, [])), list(summaries.get(e.arm, []))
        margin = _rate(prop, "success") - _rate(base, "success")
        if margin < e.min_margin - 1e-12:
            out.append(f"margin {e.arm} - {other} {margin:+.3f} ({e.arm} {_rate(prop, 'success'):.3f}, "
                       f"{other} {_rate(base, 'success'):.3f}), expected at least {e.min_margin:+}")
    if e.max_collisions is not None:
        hits = [s for s in runs if s["outcome"] == "collision"]
        if len(hits) > e.max_collisions:
            what = ", ".join(f"seed {s['seed']} hit {s.get('collided_with') or '?'}" for s in hits[:5])
            out.append(f"{len(hits)} of {n} {e.arm} trials collided ({what}), expected at most {e.max_collisions}")
    if e.max_time_to_goal_s is not None:
        slow = [s for s in runs if s["outcome"] == "success" and s["time_s"] > e.max_time_to_goal_s]
        if slow:
            what = ", ".join(f"seed {s['seed']} {s['time_s']:.1f} s" for s in slow[:5])
            out.append(f"{len(slow)} {e.arm} trials reached the goal late ({what}), "
                       f"expected within {e.max_time_to_goal_s} s")
    if e.outcome is not None:
        mismatched = [s for s in runs if s["outcome"] != e.outcome]
        if mismatched:
            what = ", ".join(f"seed {s['seed']} {s['outcome']}" for s in mismatched[:5])
            out.append(f"{len(mismatched)} of {n} {e.arm} trials did not end in {e.outcome!r} ({what})")
    totals: dict[str, int] = {}
    for s in runs:
        for b, c in s.get("behaviors", {}).items():
            totals[b] = totals.get(b, 0) + int(c)
    for b in e.behaviors_present:
        if not totals.get(b):
            out.append(f"behavior {b!r} never ran in {n} {e.arm} trials, expected it to")
    for b in e.behaviors_absent:
        if totals.get(b):
            runs_with = [s["seed"] for s in runs if s.get("behaviors", {}).get(b)]
            out.append(f"behavior {b!r} ran {totals[b]} ticks (seeds {runs_with[:5]}), expected it never to")
    return out
