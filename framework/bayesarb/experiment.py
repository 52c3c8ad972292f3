"""Trials and their statistics: the paper's comparison (DESIGN §7).

A *trial* is (scenario, arm, seed). Every arm runs on the same seeds (trial *k* of every
arm starts from the same layout), so every difference between them comes from the arms. Trials are spread over worker processes;
each worker builds one :class:`~bayesarb.control.Controller` per arm the first time it
needs it and reuses it for every later trial of that arm. Results come back re-ordered
by (arm, trial index), so the output is the same whatever the number of processes.

Statistics per arm: success, collision and time-out rates with 95% Wilson score
intervals, mean time to goal over the successes, mean path length, mean minimum
clearance, collisions broken down by what was hit. Between the arms: Fisher's exact test
(two-sided) on the success counts, of every arm against a reference arm, with Holm's
adjustment for the number of tests.
"""

from __future__ import annotations

from collections.abc import Callable, Iterable, Mapping, Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np

from .errors import BayesarbError, InputError
from .scenario import Scenario

__all__ = [
    "ARMS",
    "TrialResult",
    "TrialFailed",
    "trial_seeds",
    "make_controller",
    "run_trials",
    "wilson_interval",
    "holm_adjust",
    "fisher_exact_p",
    "collision_category",
    "arm_statistics",
    "compare_statistics",
]

ARMS: tuple[str, ...] = ("baseline", "proposed")

_SEED_MASK = 0x7FFFFFFF  # seeds stay non-negative 31-bit integers, valid for ``--seed`` anywhere


@dataclass
class TrialResult:
    """One finished trial: its arm, its index among the trials, its seed, the episode
    summary (as :class:`~bayesarb.control.EpisodeResult` gives it) and, when asked for,
    the per-tick trace."""

    arm: str
    index: int
    seed: int
    summary: dict[str, Any]
    trace: list[dict[str, Any]] | None = None

    def to_json(self) -> dict[str, Any]:
        """The ``trials.jsonl`` line: arm, seed and the episode summary."""
        return {"arm": self.arm, "seed": self.seed, "index": self.index, "summary": self.summary}


class TrialFailed(BayesarbError):
    """A trial raised an error that is not bad input (a bug in a plugin, say).

    The message names the arm and the seed, so ``bayesarb run SCENARIO --arm A --seed S``
    reproduces it on its own.
    """

    exit_code = 1

    def __init__(self, arm: str, seed: int, message: str, details: str = "") -> None:
        self.arm = arm
        self.seed = seed
        self.details = details
        super().__init__(f"trial failed (arm {arm}, seed {seed}): {message}")


# -- seeds ------------------------------------------------------------------------------


def trial_seeds(base_seed: int, n: int) -> list[int]:
    """The seeds of ``n`` trials derived from ``base_seed``; both arms use the same list.

    Derivation: the 32-bit words of ``numpy.random.SeedSequence(base_seed).generate_state``,
    masked to 31 bits, in order, skipping repeats. Two properties follow: the list is a
    prefix of the one for more trials (60 trials are the first 60 of 200), and nearby
    base seeds give unrelated trials (base 0 and base 1 share none, unlike ``base + i``).
    Each seed is a plain integer that ``bayesarb run --seed`` accepts, to replay one trial.
    """
    if int(base_seed) < 0:
        raise InputError(f"the seed must be a non-negative integer, got {base_seed}", key_path="seed")
    if int(n) < 0:
        raise InputError(f"the number of trials must be non-negative, got {n}", key_path="trials")
    from .limits import limit

    limit("trials per command").check(int(n), what="the number of trials", key_path="trials")
    n = int(n)
    words = max(n, 1)
    while True:
        state = np.random.SeedSequence(int(base_seed)).generate_state(words, dtype=np.uint32)
        seeds: list[int] = []
        seen: set[int] = set()
        for w in state:
            s = int(w) & _SEED_MASK
            if s not in seen:
                seen.add(s)
                seeds.append(s)
                if len(seeds) == n:
                    return seeds
        if n == 0:
            return []
        words *= 2  # a repeat was skipped (about once in 10^9 draws): draw more words


# -- running trials ---------------------------------------------------------------------


def make_controller(scenario: Scenario, arm: str) -> Any:
    """What runs one arm's trials (:func:`bayesarb.arms.build_arm`: a registered or a
    scenario-defined arm)."""
    from .arms import build_arm  # imported here: the arms pull in the plugin host

    return build_arm(scenario, arm)


# the factory ``run_trials`` and ``bayesarb explain`` use by default; tests replace it
_default_factory = make_controller


def _trial_error(err: Mapping[str, Any], arm: str, seed: int, worker: str = "") -> BayesarbError:
    if err["input_error"]:
        # bad input (an unknown engine, a model problem): the message already names the
        # file and key path; it is the same for every trial, so say it plainly (exit 2)
        where = f" (on {worker})" if worker.startswith("tcp://") else ""
        return InputError(err["message"] + where)
    return TrialFailed(arm, seed, f"{err['type']}: {err['message']}", err["traceback"])


def run_trials(
    scenario: Scenario,
    arms: Sequence[str] = ARMS,
    trials: int = 60,
    seed: int | None = None,
    jobs: int | None = 1,
    progress: bool = False,
    trace_trials: int = 0,
    on_result: Callable[[TrialResult], None] | None = None,
    controller_factory: Callable[[Scenario, str], Any] | None = None,
    truth: bool = False,
    executor: Any = None,
) -> list[TrialResult]:
    """Run ``trials`` seeded trials of every arm; return them ordered by (arm, index).

    ``seed`` is the base seed (default: the scenario's); :func:`trial_seeds` derives the
    trials' seeds, the same for every arm. The trials run on ``executor`` (a
    :class:`bayesarb.executors.Executor`; default: ``jobs`` local processes, ``None`` =
    every core, ``1`` = this process). The first ``trace_trials`` trials of every arm
    also return their per-tick trace (the same starts in both arms, for plots).
    ``on_result`` is called in this process with each result as it arrives (completion
    order, one trial at a time), so a caller can save finished trials before a later one
    fails or the run is interrupted. ``controller_factory(scenario, arm)`` builds what
    runs an episode (default: :class:`~bayesarb.control.Controller`); tests pass fakes.
    ``truth`` adds the world's ground truth to every row of those traces.

    A trial that raises stops the run (trials already running finish and are delivered):
    bad input becomes :class:`InputError`, anything else :class:`TrialFailed` naming the
    arm and seed.
    """
    from .executors import Job, LocalExecutor, Progress, Trial, TrialOutcome

    arms = list(arms)
    from .arms import check_arms  # the registry of arms needs the plugin host

    check_arms(scenario, arms)
    if int(trials) < 1:
        raise InputError(f"--trials must be at least 1, got {trials}", key_path="trials")
    if jobs is not None and int(jobs) < 1:
        raise InputError(f"--jobs must be at least 1, got {jobs}", key_path="jobs")
    base = scenario.seed if seed is None else int(seed)
    seeds = trial_seeds(base, int(trials))
    # interleaved (trial, arm) order: every batch holds every arm, so the workers stay balanced
    tasks = [Trial(0, arm, i, s, i < trace_trials, truth and i < trace_trials)
             for i, s in enumerate(seeds) for arm in arms]
    runner = executor if executor is not None else LocalExecutor(jobs)
    bar = Progress(len(tasks), label=f"{scenario.name}: {', '.join(arms)}", enabled=progress)
    done: list[TrialResult] = []
    failures: list[TrialOutcome] = []

    def deliver(outcome: TrialOutcome) -> bool:
        t = outcome.trial
        if outcome.error is not None:
            failures.append(outcome)
            return True  # stop: nothing new starts
        result = TrialResult(t.arm, t.index, int(t.seed), dict(outcome.summary or {}), outcome.trace)
        done.append(result)
        if on_result is not None:
            on_result(result)
        bar.update(outcome)
        return False

    try:
        runner.run(Job({0: scenario}, controller_factory), tasks, deliver)
    finally:
        bar.close()
    if failures:
        first = failures[0]
        raise _trial_error(first.error or {}, first.trial.arm, first.trial.seed, first.worker)
    order = {arm: k for k, arm in enumerate(arms)}
    return sorted(done, key=lambda r: (order[r.arm], r.index))


# -- statistics -------------------------------------------------------------------------


def wilson_interval(successes: int, n: int, confidence: float = 0.95) -> tuple[float, float]:
    """The Wilson score interval for a binomial proportion (scipy's
    ``binomtest(k, n).proportion_ci(method="wilson")``, without continuity correction).

    With p̂ = k/n and z the two-sided normal quantile::

        centre    = (p̂ + z²/(2n)) / (1 + z²/n)
        half-width = z / (1 + z²/n) · sqrt(p̂(1 − p̂)/n + z²/(4n²))

    Unlike the normal (Wald) interval it stays inside [0, 1] and is sensible at k = 0
    or k = n, which matters at the success rates this experiment produces. ``n = 0``
    gives the uninformative (0, 1).
    """
    k, n = int(successes), int(n)
    if n < 0 or k < 0 or k > n:
        raise ValueError(f"need 0 <= successes <= n, got {k} of {n}")
    if n == 0:
        return (0.0, 1.0)
    from scipy.stats import binomtest  # scipy.stats takes a while to import: only when used

    ci = binomtest(k, n).proportion_ci(confidence_level=confidence, method="wilson")
    lo = 0.0 if k == 0 else max(0.0, float(ci.low))  # exactly 0 (and 1 below), not 1e-17 off
    hi = 1.0 if k == n else min(1.0, float(ci.high))
    return (lo, hi)


def holm_adjust(pvalues: Sequence[float]) -> list[float]:
    """Holm's step-down adjustment of ``m`` p-values (family-wise error rate).

    Sorted ascending, p₍ᵢ₎ becomes max over j ≤ i of min(1, (m − j + 1) · p₍ⱼ₎); the
    adjusted values come back in the input's order. Rejecting where the adjusted p is
    below α controls the chance of any false rejection at α.
    """
    m = len(pvalues)
    order = sorted(range(m), key=lambda i: pvalues[i])
    out = [1.0] * m
    running = 0.0
    for rank, i in enumerate(order):
        running = max(running, min(1.0, (m - rank) * float(pvalues[i])))
        out[i] = running
    return out


def fisher_exact_p(k1: int, n1: int, k2: int, n2: int) -> float:
    """Two-sided p of Fisher's exact test on the 2×2 table [[k1, n1−k1], [k2, n2−k2]].

    The probability, under the hypergeometric law with the margins fixed, of every table
    no more likely than the observed one (scipy's definition of two-sided).
    """
    from scipy.stats import fisher_exact  # scipy.stats takes a while to import: only when used

    if n1 == 0 or n2 == 0:
        return 1.0
    table = np.asarray([[int(k1), int(n1 - k1)], [int(k2), int(n2 - k2)]])
    _, p = fisher_exact(table, alternative="two-sided")
    return float(min(1.0, p))


def collision_category(collided_with: str | None, moving: Iterable[str] = ()) -> str:
    """What a collision hit, as the paper counts it: ``walls``, ``cylinders``,
    ``moving_robots`` or ``other``.

    Worlds name what was hit ``"wall:north"``, ``"cylinder2"`` / ``"cylinder:2"``, and a
    moving obstacle by its scenario name (``moving``, e.g. ``"obstacle1"``) or as
    ``"robot:obstacle1"``.
    """
    other = collided_with or ""
    kind = other.split(":", 1)[0]
    if other in set(moving) or kind == "robot":
        return "moving_robots"
    if kind.startswith("wall"):
        return "walls"
    if kind.startswith("cylinder"):
        return "cylinders"
    return "other"


def _mean(values: Sequence[float]) -> float | None:
    return round(float(np.mean(values)), 6) if values else None


def arm_statistics(summaries: Sequence[Mapping[str, Any]], moving: Iterable[str] = ()) -> dict[str, Any]:
    """The ARM block of ``compare`` for one arm's episode summaries.

    Rates are fractions of all trials; ``mean_time_to_goal_s`` is over the successes
    only (``None`` when there are none); ``collisions_by`` counts collisions by what was
    hit (:func:`collision_category`; ``moving`` = the moving obstacles' names).
    """
    moving = set(moving)
    n = len(summaries)
    outcomes = [s["outcome"] for s in summaries]
    k_success = outcomes.count("success")
    k_collision = outcomes.count("collision")
    k_timeout = outcomes.count("timeout")
    by = {"walls": 0, "cylinders": 0, "moving_robots": 0, "other": 0}
    for s in summaries:
        if s["outcome"] == "collision":
            by[collision_category(s.get("collided_with"), moving)] += 1
    behaviors: dict[str, int] = {}
    for s in summaries:
        for name, count in (s.get("behaviors") or {}).items():
            behaviors[name] = behaviors.get(name, 0) + int(count)
    clearances = [float(s["min_clearance_m"]) for s in summaries if s.get("min_clearance_m") is not None]

    def rate(k: int) -> float:
        return round(k / n, 6) if n else 0.0

    def ci(k: int) -> list[float]:
        return [round(v, 6) for v in wilson_interval(k, n)]

    return {
        "success_rate": rate(k_success),
        "ci95": ci(k_success),
        "collision_rate": rate(k_collision),
        "collision_ci95": ci(k_collision),
        "timeout_rate": rate(k_timeout),
        "timeout_ci95": ci(k_timeout),
        "mean_time_to_goal_s": _mean([float(s["time_s"]) for s in summaries if s["outcome"] == "success"]),
        "trials": n,
        "successes": k_success,
        "collisions": k_collision,
        "timeouts": k_timeout,
        "collisions_by": by,
        "mean_path_length_m": _mean([float(s["path_length_m"]) for s in summaries]),
        "mean_min_clearance_m": _mean(clearances),
        "mean_avoidances": _mean([float(s.get("avoidances", 0)) for s in summaries]),
        "behavior_ticks": dict(sorted(behaviors.items())),
    }


def compare_statistics(results: Sequence[TrialResult], arms: Sequence[str] = ARMS,
                       moving: Iterable[str] = (), reference: str | None = None) -> dict[str, Any]:
    """Per-arm statistics and Fisher's exact tests between the arms.

    ``arms`` maps each arm to :func:`arm_statistics`. ``fisher_p`` is baseline against
    proposed, unadjusted, when both ran (the paper's comparison; ``None`` otherwise).
    ``pairwise`` tests every other arm against ``reference`` (default: ``baseline`` if it
    ran, else the first arm) on the success counts, with Holm's adjustment over those
    tests (``p_holm``) and the difference in success rate (``arm − reference``).
    """
    moving = list(moving)
    arms = list(arms)
    per_arm = {arm: arm_statistics([r.summary for r in results if r.arm == arm], moving) for arm in arms}

    def fisher(a: str, b: str) -> float:
        x, y = per_arm[a], per_arm[b]
        return fisher_exact_p(x["successes"], x["trials"], y["successes"], y["trials"])

    p = fisher("baseline", "proposed") if "baseline" in per_arm and "proposed" in per_arm else None
    if reference is None:
        reference = "baseline" if "baseline" in per_arm else (arms[0] if arms else None)
    others = [a for a in arms if a != reference]
    raw = [fisher(a, reference) for a in others]  # type: ignore[arg-type]
    adjusted = holm_adjust(raw)
    pairwise = [{"arm": a, "reference": reference,
                 "difference": round(per_arm[a]["success_rate"] - per_arm[reference]["success_rate"], 6),  # type: ignore[index]
                 "fisher_p": pr, "p_holm": ph} for a, pr, ph in zip(others, raw, adjusted)]
    return {"arms": per_arm, "fisher_p": p, "reference": reference, "pairwise": pairwise}
